//! Plant and controller as two processes over iceoryx2 shared memory, lock-step.
//!
//! Five services under a per-run prefix (so that parallel runs never cross-talk):
//! `{prefix}/state` (plant → controller, [`StateMsg`]), `{prefix}/actuation`
//! (controller → plant, [`ActuationMsg`]), `{prefix}/board` (a board's bridge → plant,
//! [`BoardMsg`]: re-designs, memory, faults; a host controller sends none), and the events
//! `{prefix}/state-ready` and `{prefix}/actuation-ready` that wake a waiting peer.
//!
//! **Spin, then wait.** A busy-poll round trip is a few microseconds, while a blocking event
//! wait pays a scheduler wake-up (tens of microseconds on a VM), more than the controller's
//! whole step (docs/PERFORMANCE.md has the figures, `cargo bench -p harness --bench hil`
//! measures them). So each receive first spins on the subscriber for a bounded time, and only
//! then waits on the event in slices of at most [`SLICE`], checking the peer's health between
//! slices. The plant spins for [`PLANT_SPIN`], a few controller steps; the controller spins for
//! [`CONTROLLER_SPIN`], more than the plant's wall time for one control period, so that in a
//! running loop neither side pays the wake-up. Every receive ends: with an answer, a dead peer,
//! or the stall timeout.

use std::process::Child;
use std::time::{Duration, Instant};

use iceoryx2::config::Config;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use controller::estimate::Reading;

use crate::ELEMENTS;
use crate::link::{Ending, Link, LinkError, LinkReport};
use crate::wire::{ActuationMsg, BoardMsg, Fill, LAYOUT_VERSION, Measured, StateMsg};

/// How long the plant busy-polls for an answer before it blocks on the event.
pub const PLANT_SPIN: Duration = Duration::from_micros(200);
/// How long the controller busy-polls for the next state before it blocks on the event.
pub const CONTROLLER_SPIN: Duration = Duration::from_millis(3);
/// The longest single blocking wait, between health checks.
pub const SLICE: Duration = Duration::from_millis(1);
/// How often a waiting plant asks iceoryx2 whether a controller it did not start (so cannot
/// reap) is still alive: a killed node is found dead within about this time.
pub const NODE_HEALTH: Duration = Duration::from_millis(20);

type Ipc = ipc::Service;

fn ipc<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> LinkError {
    move |e| LinkError::Ipc(format!("{what}: {e:?}"))
}

/// A node that first removes what crashed runs left in shared memory.
fn node() -> Result<Node<Ipc>, LinkError> {
    // Only errors: the default configuration is what these nodes are meant to use.
    set_log_level(LogLevel::Error);
    let node = NodeBuilder::new()
        .config(&per_user_config()?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(ipc("create node"))?;
    node.try_cleanup_dead_nodes();
    Ok(node)
}

/// iceoryx2's configuration with a root folder and file prefix of this user's own, where the
/// configuration leaves iceoryx2's default (`/tmp/iceoryx2/`): the first user to create that
/// folder owns it (mode 0750), and every other user's nodes would fail to start. Both nodes of
/// a run belong to one user, so they still meet.
fn per_user_config() -> Result<Config, LinkError> {
    let mut config = Config::global_config().clone();
    if config.global.root_path().as_bytes() != b"/tmp/iceoryx2/" {
        return Ok(config);
    }
    let uid = std::fs::metadata("/proc/self").map_or(0, |m| {
        use std::os::unix::fs::MetadataExt;
        m.uid()
    });
    let root = Path::new(format!("/tmp/iceoryx2-u{uid}/").as_bytes()).map_err(ipc("root path"))?;
    config.global.set_root_path(&root);
    config.global.prefix =
        FileName::new(format!("iox2_u{uid}_").as_bytes()).map_err(ipc("file prefix"))?;
    Ok(config)
}

fn name(prefix: &str, what: &str) -> Result<ServiceName, LinkError> {
    ServiceName::new(&format!("{prefix}/{what}")).map_err(ipc("service name"))
}

/// The five services, opened or created with the same settings on both sides.
struct Services<const N: usize> {
    state: PubSubFactory<Ipc, StateMsg<N>, ()>,
    actuation: PubSubFactory<Ipc, ActuationMsg, ()>,
    board: PubSubFactory<Ipc, BoardMsg, ()>,
    state_ready: EventFactory<Ipc>,
    actuation_ready: EventFactory<Ipc>,
}

impl<const N: usize> Services<N> {
    fn open(node: &Node<Ipc>, prefix: &str) -> Result<Self, LinkError> {
        Ok(Self {
            state: pubsub(node, prefix, "state")?,
            actuation: pubsub(node, prefix, "actuation")?,
            board: pubsub(node, prefix, "board")?,
            state_ready: event(node, prefix, "state-ready")?,
            actuation_ready: event(node, prefix, "actuation-ready")?,
        })
    }
}

/// A publish–subscribe service of one publisher and one subscriber, no history: lock-step
/// needs no more than a few samples in flight (a board's reports are drained at every
/// exchange).
fn pubsub<T: std::fmt::Debug + ZeroCopySend>(
    node: &Node<Ipc>,
    prefix: &str,
    what: &str,
) -> Result<PubSubFactory<Ipc, T, ()>, LinkError> {
    node.service_builder(&name(prefix, what)?)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(4)
        .history_size(0)
        .max_publishers(1)
        .max_subscribers(1)
        .open_or_create()
        .map_err(|e| LinkError::Ipc(format!("{what} service: {e:?}")))
}

/// An event service that wakes a waiting peer.
fn event(node: &Node<Ipc>, prefix: &str, what: &str) -> Result<EventFactory<Ipc>, LinkError> {
    node.service_builder(&name(prefix, what)?)
        .event()
        .open_or_create()
        .map_err(|e| LinkError::Ipc(format!("{what} event: {e:?}")))
}

/// Sends `msg` in place: loan shared memory, default-initialise it there, fill, send.
fn send_state<const N: usize>(
    publisher: &Publisher<Ipc, StateMsg<N>, ()>,
    fill: impl FnOnce(&mut StateMsg<N>),
) -> Result<(), LinkError> {
    let mut sample = publisher.loan_uninit().map_err(ipc("loan state"))?;
    // SAFETY: `placement_default` writes a complete `StateMsg` (all plain numbers) into the
    // loaned, properly aligned payload, after which it is initialised.
    #[allow(unsafe_code)]
    let mut sample = unsafe {
        StateMsg::<N>::placement_default(sample.payload_mut().as_mut_ptr());
        sample.assume_init()
    };
    fill(sample.payload_mut());
    sample.send().map_err(ipc("send state"))?;
    Ok(())
}

/// The plant's end of the link to a controller of `N` elements: it owns the controller's
/// child process.
pub struct PlantLink<const N: usize = ELEMENTS> {
    publisher: Publisher<Ipc, StateMsg<N>, ()>,
    subscriber: Subscriber<Ipc, ActuationMsg, ()>,
    board: Subscriber<Ipc, BoardMsg, ()>,
    notifier: Notifier<Ipc>,
    listener: Listener<Ipc>,
    node: Node<Ipc>,
    services: Services<N>,
    child: Option<Child>,
    stall: Duration,
    /// The answers rejected so far, the last one's reason, and a board's reports.
    pub report: LinkReport,
}

impl<const N: usize> PlantLink<N> {
    /// Opens the services under `prefix`, then waits (up to `startup`) until the controller
    /// (the process `child`, if this end started it) has its ports, so that no sample is sent
    /// before its subscriber exists. An exchange then fails as stalled when an answer takes
    /// longer than `stall` of wall time.
    pub fn connect(
        prefix: &str,
        mut child: Option<Child>,
        stall: Duration,
        startup: Duration,
    ) -> Result<Self, LinkError> {
        let node = node()?;
        let services = Services::open(&node, prefix)?;
        let publisher = services
            .state
            .publisher_builder()
            .create()
            .map_err(ipc("state publisher"))?;
        let subscriber = services
            .actuation
            .subscriber_builder()
            .create()
            .map_err(ipc("actuation subscriber"))?;
        let board = services
            .board
            .subscriber_builder()
            .create()
            .map_err(ipc("board subscriber"))?;
        let notifier = services
            .state_ready
            .notifier_builder()
            .create()
            .map_err(ipc("notifier"))?;
        let listener = services
            .actuation_ready
            .listener_builder()
            .create()
            .map_err(ipc("listener"))?;
        let start = Instant::now();
        loop {
            let ready = services.state.dynamic_config().number_of_subscribers() >= 1
                && services.actuation.dynamic_config().number_of_publishers() >= 1
                && services
                    .actuation_ready
                    .dynamic_config()
                    .number_of_notifiers()
                    >= 1;
            if ready {
                break;
            }
            if let Some(status) = exited(&mut child)? {
                return Err(LinkError::PeerDied(format!(
                    "exited before connecting: {status}"
                )));
            }
            if start.elapsed() > startup {
                if let Some(c) = child.as_mut() {
                    let _ = c.kill();
                }
                return Err(LinkError::Ipc(format!(
                    "the controller node did not connect within {:.1} s",
                    startup.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(Self {
            publisher,
            subscriber,
            board,
            notifier,
            listener,
            node,
            services,
            child,
            stall,
            report: LinkReport::default(),
        })
    }

    /// Sends the state `fill` writes (numbered `seq`) and waits for its answer: a spin, then
    /// event waits, until the answer comes, the controller is found dead, or the stall timeout
    /// passes. Rejected answers are counted and skipped.
    pub fn exchange_with(
        &mut self,
        fill: impl FnOnce(&mut StateMsg<N>),
        seq: u64,
    ) -> Result<ActuationMsg, LinkError> {
        send_state(&self.publisher, fill)?;
        self.notifier.notify().map_err(ipc("notify"))?;
        let start = Instant::now();
        let mut health = start;
        loop {
            if let Some(answer) = self.receive(seq)? {
                return Ok(answer);
            }
            let waited = start.elapsed();
            if waited < PLANT_SPIN {
                std::hint::spin_loop();
                continue;
            }
            self.check_alive(&mut health)?;
            if waited > self.stall {
                return Err(LinkError::Stalled {
                    seq,
                    after: self.stall.as_secs_f64(),
                });
            }
            let slice = SLICE.min(self.stall.saturating_sub(waited));
            self.listener
                .timed_wait(|_| {}, slice)
                .map_err(ipc("wait"))?;
        }
    }

    /// The first valid answer to `seq` waiting in the subscriber, if any; invalid ones are
    /// counted and dropped.
    fn receive(&mut self, seq: u64) -> Result<Option<ActuationMsg>, LinkError> {
        self.drain_board()?;
        while let Some(sample) = self.subscriber.receive().map_err(ipc("receive"))? {
            let answer = *sample.payload();
            match answer.check(seq) {
                Ok(()) => return Ok(Some(answer)),
                Err(r) => self.report.reject(r),
            }
        }
        Ok(None)
    }

    /// Moves a board's reports into [`Self::report`].
    fn drain_board(&mut self) -> Result<(), LinkError> {
        while let Some(sample) = self.board.receive().map_err(ipc("receive board"))? {
            self.report.board.push(*sample.payload());
        }
        Ok(())
    }

    /// Fails if the controller is dead: a child process of this end that exited (checked on
    /// every call), or a controller node that iceoryx2 finds dead (every [`NODE_HEALTH`]).
    /// A board's fault record, if it sent one, is the error's reason.
    fn check_alive(&mut self, last: &mut Instant) -> Result<(), LinkError> {
        if let Some(status) = exited(&mut self.child)? {
            self.drain_board()?;
            return Err(LinkError::PeerDied(match self.report.fault() {
                Some(fault) => format!("{fault}; {status}"),
                None => status,
            }));
        }
        if self.child.is_none() && last.elapsed() >= NODE_HEALTH {
            *last = Instant::now();
            self.node.try_cleanup_dead_nodes();
            if self
                .services
                .actuation
                .dynamic_config()
                .number_of_publishers()
                == 0
            {
                return Err(LinkError::PeerDied(
                    "its iceoryx2 node is dead or gone".into(),
                ));
            }
        }
        Ok(())
    }

    /// Tells the controller the run is over and reaps it (killing it if it lingers); keeps
    /// what a board's bridge reports on its way out. A board in the loop (one that reported a
    /// re-design) is given up to 2 s for its last report, the memory it used, whether this end
    /// started its bridge or not.
    pub fn finish(&mut self, seq: u64, time: f64) {
        let nothing = Measured::Reading(&Reading::NONE);
        let _ = send_state(&self.publisher, |m| {
            m.fill_measured(seq, time, true, nothing)
        });
        let _ = self.notifier.notify();
        let board = self.report.board.iter().any(|m| m.kind == BoardMsg::DESIGN);
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(2) {
            let _ = self.drain_board();
            let reported = !board || self.report.board.iter().any(|m| m.kind == BoardMsg::USAGE);
            let gone = match self.child.as_mut() {
                Some(c) => matches!(c.try_wait(), Ok(Some(_))),
                None => true,
            };
            if reported && gone {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        if let Some(mut child) = self.child.take() {
            if !matches!(child.try_wait(), Ok(Some(_))) {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
        let _ = self.drain_board();
    }

    /// Ends a failed run: a controller process this end started is killed and reaped (a hung
    /// one would otherwise linger; a dead one is only reaped).
    pub fn abort(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }

    /// The controller's process id, if this end started it.
    pub fn child_id(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }
}

impl<const N: usize> Link for PlantLink<N> {
    fn exchange(
        &mut self,
        seq: u64,
        time: f64,
        measured: Measured<'_>,
    ) -> Result<ActuationMsg, LinkError> {
        self.exchange_with(|m| m.fill_measured(seq, time, false, measured), seq)
    }

    fn close(mut self: Box<Self>, ending: Ending) -> LinkReport {
        match ending {
            Ending::Completed { seq, time } => self.finish(seq, time),
            Ending::Failed => self.abort(),
        }
        self.report
    }
}

/// The exit status of the controller process, if it has exited.
fn exited(child: &mut Option<Child>) -> Result<Option<String>, LinkError> {
    match child.as_mut() {
        Some(c) => Ok(c
            .try_wait()
            .map_err(ipc("child status"))?
            .map(|s| s.to_string())),
        None => Ok(None),
    }
}

/// The controller's end of the link, for a controller of `N` elements: the ports of a
/// controller node, or of a board's bridge.
pub struct Server<const N: usize = ELEMENTS> {
    node: Node<Ipc>,
    services: Services<N>,
    subscriber: Subscriber<Ipc, StateMsg<N>, ()>,
    publisher: Publisher<Ipc, ActuationMsg, ()>,
    board: Publisher<Ipc, BoardMsg, ()>,
    listener: Listener<Ipc>,
    notifier: Notifier<Ipc>,
}

impl<const N: usize> Server<N> {
    /// Opens the services under `prefix` and this end's ports.
    pub fn open(prefix: &str) -> Result<Self, LinkError> {
        let node = node()?;
        let services = Services::open(&node, prefix)?;
        Ok(Self {
            subscriber: services
                .state
                .subscriber_builder()
                .create()
                .map_err(ipc("state subscriber"))?,
            publisher: services
                .actuation
                .publisher_builder()
                .create()
                .map_err(ipc("actuation publisher"))?,
            board: services
                .board
                .publisher_builder()
                .create()
                .map_err(ipc("board publisher"))?,
            listener: services
                .state_ready
                .listener_builder()
                .create()
                .map_err(ipc("listener"))?,
            notifier: services
                .actuation_ready
                .notifier_builder()
                .create()
                .map_err(ipc("notifier"))?,
            node,
            services,
        })
    }

    /// Sends a board's report to the plant (it reads them at its next exchange).
    pub fn report(&self, msg: BoardMsg) -> Result<(), LinkError> {
        let out = self.board.loan_uninit().map_err(ipc("loan board"))?;
        out.write_payload(msg).send().map_err(ipc("send board"))?;
        Ok(())
    }

    /// Answers each state (read in place in shared memory) with the messages `answer`
    /// returns, in order, until the plant's stop message or the plant's disappearance;
    /// returns the number of states answered. An error from `answer` ends the loop with it.
    /// Between states it busy-polls for `spin` (see [`CONTROLLER_SPIN`]), then waits on the
    /// event.
    pub fn serve<R: IntoIterator<Item = ActuationMsg>>(
        &mut self,
        spin: Duration,
        mut answer: impl FnMut(&Self, &StateMsg<N>) -> Result<R, LinkError>,
    ) -> Result<u64, LinkError> {
        let mut answered = 0;
        let mut idle = Instant::now();
        let mut health = Instant::now();
        let mut seen_plant = false;
        loop {
            if let Some(sample) = self.subscriber.receive().map_err(ipc("receive"))? {
                let msg = sample.payload();
                if msg.version != LAYOUT_VERSION {
                    return Err(LinkError::Ipc(format!(
                        "the plant sends message layout {}, this controller reads \
                         {LAYOUT_VERSION}",
                        msg.version
                    )));
                }
                if msg.is_stop() {
                    return Ok(answered);
                }
                let replies = answer(self, msg)?;
                drop(sample);
                seen_plant = true;
                for reply in replies {
                    let out = self
                        .publisher
                        .loan_uninit()
                        .map_err(ipc("loan actuation"))?;
                    out.write_payload(reply)
                        .send()
                        .map_err(ipc("send actuation"))?;
                }
                self.notifier.notify().map_err(ipc("notify"))?;
                answered += 1;
                idle = Instant::now();
                continue;
            }
            if idle.elapsed() < spin {
                std::hint::spin_loop();
                continue;
            }
            // Is the plant still there? A killed plant's ports stay registered until its dead
            // node is cleaned up, which this does.
            if health.elapsed() > Duration::from_millis(100) {
                health = Instant::now();
                self.node.try_cleanup_dead_nodes();
                let plant = self.services.state.dynamic_config().number_of_publishers() > 0;
                if seen_plant && !plant {
                    return Ok(answered);
                }
                seen_plant |= plant;
            }
            self.listener
                .timed_wait(|_| {}, SLICE)
                .map_err(ipc("wait"))?;
        }
    }
}

/// [`Server::serve`] on fresh ports under `prefix`, for an answer that needs nothing else.
pub fn serve<const N: usize, R: IntoIterator<Item = ActuationMsg>>(
    prefix: &str,
    mut answer: impl FnMut(&StateMsg<N>) -> R,
) -> Result<u64, LinkError> {
    Server::<N>::open(prefix)?.serve(CONTROLLER_SPIN, |_, msg| Ok(answer(msg)))
}
