//! Processor in the loop: the firmware (`firmware/mps2-an386`, `Controller<f32, N>` on the
//! scenario's grid) on QEMU's `mps2-an386`, bridged to the plant.
//!
//! ```text
//! plant node ⇄ iceoryx2 ⇄ bridge (this module) ⇄ shared RAM (the mailbox) ⇄ firmware on QEMU
//! ```
//!
//! The bridge is a controller node to the plant (the same services, [`Server`]) and the
//! host's end of the board's mailbox ([`wire::mailbox`]) to the firmware: it starts QEMU with
//! the board's PSRAM backed by a file it maps ([`SharedRam`]), sets the controller up, and
//! then turns each state into a request (single precision, with the phase's task; the
//! sensors' reading instead of the state when the scenario has sensors, which the board's
//! estimator takes) and each answer into an [`ActuationMsg`] with the step's instruction
//! count, the estimator's part and its counts. A re-design the board ran
//! and, at the end, its memory use go to the plant as [`BoardMsg`]s. A real board would sit
//! behind another bridge (serial, USB) that keeps the same two ends.
//!
//! **Faults.** If QEMU exits or is killed, the bridge reports the board's fault record (if the
//! firmware's HardFault handler wrote one) and exits with an error; the plant sees its
//! controller die. QEMU dies with the bridge (`PR_SET_PDEATHSIG`), so that a killed or stalled
//! run leaves no emulator behind.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use controller::design::{Grasp, Reach, Task};
use wire::mailbox::{
    Answer, Code, Command as BoardCommand, IntegralSettingsMsg, MAILBOX_VERSION, Mailbox, Request,
    SensingMsg, SettingsMsg, TaskKind, TaskMsg,
};

use crate::ELEMENTS;
use crate::hil::Server;
use crate::link::LinkError;
use crate::scenario::Scenario;
use crate::setup::{ControllerSetup, Schedule, Sensing, Setup};
use crate::shared_ram::{self, SharedRam};
use crate::state;
use crate::wire::{ActuationMsg, BoardMsg};

/// The board's QEMU options besides the firmware and the shared RAM
/// (`firmware/mps2-an386/pil.args`).
const QEMU_ARGS: &str = include_str!("../../firmware/mps2-an386/pil.args");

/// The emulator the board runs on.
pub const QEMU: &str = "qemu-system-arm";

/// How long the board may take to boot and announce itself.
const BOOT: Duration = Duration::from_secs(20);

/// How long the bridge sleeps between looks at the mailbox: a fraction of an emulated control
/// step, short enough to add little to its latency, long enough that the bridge does not take
/// a core from QEMU or the plant as a busy poll would.
const LOOK: Duration = Duration::from_micros(20);

/// How long the bridge busy-polls for the plant's next state before it waits on the event:
/// short, for the same reason.
const STATE_SPIN: Duration = Duration::from_micros(20);

/// What the bridge runs.
#[derive(Clone, Debug)]
pub struct BridgeOptions {
    /// The firmware's ELF file.
    pub firmware: PathBuf,
    /// Fault injection, for tests: the state of this number is answered by a deliberate
    /// fault on the board instead of a step.
    pub fault_at: Option<u64>,
}

/// What a firmware is built with besides the law (its cargo features).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Features {
    /// The estimator (`estimator`): the board reads sensors.
    pub estimator: bool,
    /// The integral action (`integral`).
    pub integral: bool,
    /// The anytime re-design (`anytime`).
    pub anytime: bool,
    /// The tip's trim (`trim`, which brings in `integral` and `anytime`).
    pub trim: bool,
}

impl Features {
    /// The law alone, each design made at once.
    pub const NONE: Self = Self {
        estimator: false,
        integral: false,
        anytime: false,
        trim: false,
    };

    /// What `controller` needs of the board.
    pub fn of(controller: &ControllerSetup) -> Self {
        Self {
            estimator: controller.sensing.reads(),
            integral: controller.integral.is_some(),
            anytime: controller.anytime,
            trim: controller.tip_gain.is_some(),
        }
    }

    /// The features' names, in cargo's order.
    fn names(self) -> impl Iterator<Item = &'static str> {
        [
            ("anytime", self.anytime),
            ("estimator", self.estimator),
            ("integral", self.integral),
            ("trim", self.trim),
        ]
        .into_iter()
        .filter_map(|(name, on)| on.then_some(name))
    }
}

/// The firmware's ELF: `firmware` if given, else built from this source tree with cargo for a
/// controller of `elements` elements, with `features` (`firmware-mps2-an386` for
/// `thumbv7em-none-eabihf` with the workspace's `firmware` profile and [`lto`], in
/// `target/pil` for the plant's grid and `target/pil-nc<elements>` for another, `-anytime`,
/// `-estimator`, `-integral` and `-trim` appended with those features: folders of their own,
/// so that the build never waits for an outer cargo's lock). A no-op build when up to date.
pub fn firmware(
    firmware: Option<&Path>,
    elements: usize,
    features: Features,
) -> Result<PathBuf, String> {
    if let Some(path) = firmware {
        return if path.is_file() {
            Ok(path.to_path_buf())
        } else {
            Err(format!("no firmware at {}", path.display()))
        };
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .filter(|r| r.join("firmware/mps2-an386/Cargo.toml").is_file())
        .ok_or("the firmware's source is not here: pass --firmware ELF")?;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut folder = if elements == ELEMENTS {
        "target/pil".to_string()
    } else {
        format!("target/pil-nc{elements}")
    };
    for name in features.names() {
        folder.push('-');
        folder.push_str(name);
    }
    let names: Vec<_> = features.names().collect();
    let target_dir = root.join(folder);
    let status = Command::new(cargo)
        .current_dir(root)
        .env(GRID_VARIABLE, elements.to_string())
        .env(LTO_VARIABLE, lto(elements))
        .args([
            "build",
            "--profile",
            "firmware",
            "-q",
            "-p",
            "firmware-mps2-an386",
        ])
        .args(["--target", "thumbv7em-none-eabihf", "--target-dir"])
        .arg(&target_dir)
        .args((!names.is_empty()).then(|| format!("--features={}", names.join(","))))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .status()
        .map_err(|e| format!("cannot run cargo to build the firmware: {e}"))?;
    if !status.success() {
        return Err(format!(
            "building the firmware failed ({status}); it needs the thumbv7em-none-eabihf \
             target (rustup target add thumbv7em-none-eabihf, or cargo xtask setup)"
        ));
    }
    Ok(target_dir.join("thumbv7em-none-eabihf/firmware/firmware-mps2-an386"))
}

/// The firmware's build-time setting of its controller's grid.
const GRID_VARIABLE: &str = "CYBEROCTOPUS_CONTROLLER_ELEMENTS";

/// Cargo's override of the `firmware` profile's link-time optimisation.
const LTO_VARIABLE: &str = "CARGO_PROFILE_FIRMWARE_LTO";

/// The `firmware` profile's LTO for a controller of `elements` elements: the profile's fat LTO
/// but at the plant's grid, whose firmware links without it. LTO's passes run the step's code
/// at the profile's `opt-level = "z"` too: at 25 elements the step costs within 2 % of what
/// it does without, at 100 6 % more, over the step's floor (docs/PIL.md, "The firmware's
/// build").
fn lto(elements: usize) -> &'static str {
    if elements == ELEMENTS { "false" } else { "fat" }
}

/// The bridge: starts the board, sets it up for `scenario` and serves the plant under
/// `prefix` until its last state; returns the number of states answered.
pub fn bridge(prefix: &str, scenario: &Scenario, opts: &BridgeOptions) -> Result<u64, LinkError> {
    let Setup {
        controller,
        schedule,
        ..
    } = Setup::of(scenario);
    controller::at_grid!(
        controller.grid,
        bridge_at(prefix, &controller, &schedule, opts)
    )
}

/// [`bridge`] to a board of `N` elements.
fn bridge_at<const N: usize>(
    prefix: &str,
    controller: &ControllerSetup,
    schedule: &Schedule,
    opts: &BridgeOptions,
) -> Result<u64, LinkError> {
    tight_sleeps();
    let mut board = BoardLink::<N>::start(&opts.firmware, &prefix.replace('/', "-"))?;
    board.configure(controller)?;
    let mut server = Server::<N>::open(prefix)?;
    let mut request = Box::new(Request::EMPTY);
    let reads = controller.sensing.reads();
    let answered = server.serve(STATE_SPIN, |server, msg| {
        let phase = schedule.phase_at(msg.time);
        request.command = if opts.fault_at == Some(msg.seq) {
            BoardCommand::Fault
        } else {
            BoardCommand::Step
        }
        .into();
        request.seq = msg.seq;
        request.phase = phase as u32;
        request.task = task_msg(schedule.task(phase));
        if reads {
            state::reading_to_single(&msg.reading, &mut request.reading);
        } else {
            state::to_single(&msg.state, &mut request.state);
        }
        board.answer(&request, server).map(|a| [a])
    })?;
    let usage = board.stop()?.usage;
    server.report(BoardMsg {
        usage,
        ..BoardMsg::empty(BoardMsg::USAGE)
    })?;
    Ok(answered)
}

/// The mailbox's own round trip: boots the board on `firmware` (built for the plant's grid,
/// [`ELEMENTS`]: `firmware(None, ELEMENTS, Features::NONE)`) and times `trips` requests
/// that it answers without work ([`BoardCommand::Echo`]); returns each trip's wall time, s.
pub fn echo_round_trips(firmware: &Path, trips: u64) -> Result<Vec<f64>, LinkError> {
    tight_sleeps();
    let mut board =
        BoardLink::<ELEMENTS>::start(firmware, &format!("echo-{}", std::process::id()))?;
    let mut request = Box::new(Request::EMPTY);
    request.command = BoardCommand::Echo.into();
    let mut times = Vec::new();
    for seq in 0..trips {
        request.seq = seq;
        let start = Instant::now();
        board.exchange(&request)?;
        times.push(start.elapsed().as_secs_f64());
    }
    board.stop()?;
    Ok(times)
}

/// The answer as the plant reads it.
fn actuation(answer: &Answer) -> ActuationMsg {
    ActuationMsg {
        seq: answer.seq,
        activations: answer.activations.map(f64::from),
        error_norm: f64::from(answer.error_norm),
        status: answer.status,
        iterations: answer.iterations,
        instructions: u64::from(answer.instructions),
        estimator_instructions: u64::from(answer.estimator_instructions),
        period_instructions: u64::from(answer.period_instructions),
        sensing: answer.sensing,
        integral: answer.integral,
    }
}

/// A task as the board receives it, in single precision.
fn task_msg(task: Task<f64>) -> TaskMsg {
    match task {
        Task::Reach(Reach { target }) => TaskMsg {
            kind: TaskKind::Reach.into(),
            point: target.map(|v| v as f32),
            radius: 0.0,
        },
        Task::Grasp(Grasp { centre, radius }) => TaskMsg {
            kind: TaskKind::Grasp.into(),
            point: centre.map(|v| v as f32),
            radius: radius as f32,
        },
    }
}

/// QEMU running the firmware.
struct Emulator {
    child: Child,
}

/// Asks the kernel to wake this process's short sleeps on time (1 µs of slack instead of the
/// default 50 µs), so that the bridge's looks at the mailbox are [`LOOK`] apart.
fn tight_sleeps() {
    // SAFETY: `prctl(PR_SET_TIMERSLACK)` only sets this thread's timer slack.
    #[allow(unsafe_code)]
    unsafe {
        libc::prctl(libc::PR_SET_TIMERSLACK, 1000 as libc::c_ulong);
    }
}

impl Emulator {
    /// Starts QEMU on `firmware` with the board's PSRAM backed by the file `ram`.
    fn start(firmware: &Path, ram: &Path) -> Result<Self, LinkError> {
        let mut args: Vec<String> = QEMU_ARGS.split_whitespace().map(String::from).collect();
        // The machine's main RAM (the PSRAM) is the shared file.
        if let Some(i) = args.iter().position(|a| a == "-machine") {
            if let Some(machine) = args.get_mut(i + 1) {
                machine.push_str(",memory-backend=ram0");
            }
        }
        let backend = format!(
            "memory-backend-file,id=ram0,size={}M,mem-path={},share=on",
            shared_ram::SIZE >> 20,
            ram.display()
        );
        let mut command = Command::new(QEMU);
        command
            .args(&args)
            .args(["-object", &backend, "-kernel"])
            .arg(firmware)
            .stdin(Stdio::null())
            .stdout(Stdio::null());
        // SAFETY: `prctl` is async-signal-safe and touches no memory of this process; it asks
        // the kernel to kill the emulator when the bridge dies.
        #[allow(unsafe_code)]
        unsafe {
            command.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) == -1 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = command.spawn().map_err(|e| {
            LinkError::Ipc(format!(
                "cannot start {QEMU}: {e} (Debian's package qemu-system-arm; cargo xtask setup \
                 installs it)"
            ))
        })?;
        Ok(Self { child })
    }

    /// How QEMU ended, if it has.
    fn exited(&mut self) -> Option<String> {
        match self.child.try_wait() {
            Ok(Some(status)) => Some(status.to_string()),
            Ok(None) => None,
            Err(e) => Some(e.to_string()),
        }
    }

    /// Waits up to `patience` for QEMU to exit, then kills it.
    fn wait(&mut self, patience: Duration) {
        let start = Instant::now();
        while start.elapsed() < patience {
            if self.exited().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        if self.exited().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The host's end of the mailbox of a board of `N` elements: the board's RAM and the
/// emulator running it.
struct BoardLink<const N: usize> {
    ram: SharedRam,
    emulator: Emulator,
    /// The answer slot's sequence number last read.
    seen: u32,
}

impl<const N: usize> BoardLink<N> {
    /// Creates the board's RAM (named after `tag` until QEMU has it open), starts QEMU on
    /// `firmware` and waits for the board to announce itself.
    fn start(firmware: &Path, tag: &str) -> Result<Self, LinkError> {
        let ram = SharedRam::create(tag)
            .map_err(|e| LinkError::Ipc(format!("cannot create the board's RAM file: {e}")))?;
        let emulator = Emulator::start(firmware, ram.path())?;
        let mut board = Self {
            ram,
            emulator,
            seen: 0,
        };
        let booted = board.boot();
        // QEMU has the file open, or is gone: either way its name is no longer needed.
        board.ram.unlink();
        booted.map(|()| board)
    }

    fn mailbox(&self) -> &Mailbox<N> {
        self.ram.mailbox()
    }

    /// Exchanges a step `request` and turns the answer into the plant's message; a re-design
    /// the board ran, or its fault record if it died, goes to the plant through `server`.
    fn answer(
        &mut self,
        request: &Request<N>,
        server: &Server<N>,
    ) -> Result<ActuationMsg, LinkError> {
        let answer = match self.exchange(request) {
            Ok(a) => a,
            Err(e) => {
                if let Some(fault) = self.fault() {
                    let _ = server.report(fault);
                }
                return Err(e);
            }
        };
        if answer.design.done != 0 {
            server.report(BoardMsg {
                phase: request.phase,
                seq: request.seq,
                design: answer.design,
                ..BoardMsg::empty(BoardMsg::DESIGN)
            })?;
        }
        Ok(actuation(&answer))
    }

    /// Stops the board (its answer carries the memory it used) and waits for QEMU to exit.
    fn stop(&mut self) -> Result<Answer, LinkError> {
        let mut request = Box::new(Request::EMPTY);
        request.command = BoardCommand::Stop.into();
        let answer = self.exchange(&request)?;
        self.emulator.wait(Duration::from_secs(2));
        Ok(answer)
    }

    /// Waits until the board announces itself; checks its mailbox version.
    fn boot(&mut self) -> Result<(), LinkError> {
        let start = Instant::now();
        loop {
            if let Some((version, elements)) = self.mailbox().board_version() {
                if version != MAILBOX_VERSION {
                    return Err(LinkError::Ipc(format!(
                        "the board's mailbox is version {version}, this bridge reads \
                         {MAILBOX_VERSION}"
                    )));
                }
                if elements as usize != N {
                    return Err(LinkError::Ipc(format!(
                        "the firmware's controller has {elements} elements, the scenario's \
                         {N} (`controller_elements`; build it with {GRID_VARIABLE}={N})"
                    )));
                }
                return Ok(());
            }
            if let Some(status) = self.emulator.exited() {
                return Err(LinkError::PeerDied(format!(
                    "{QEMU} exited before the board started: {status}"
                )));
            }
            if start.elapsed() > BOOT {
                return Err(LinkError::Ipc(format!(
                    "the board did not start within {} s",
                    BOOT.as_secs()
                )));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Sets the controller up as `controller`: Hill's law, the couple weight, the muscle
    /// strength, the integral action and its trim, and the sensors its estimator reads, if
    /// any.
    fn configure(&mut self, controller: &ControllerSetup) -> Result<(), LinkError> {
        let mut request = Box::new(Request::EMPTY);
        request.command = BoardCommand::Configure.into();
        request.settings = SettingsMsg {
            hill: u32::from(controller.arm.muscles.hill.enabled),
            anytime: u32::from(controller.anytime),
            couple_weight: controller.law.couple_weight,
            strength: controller.strength,
            integral: controller.integral.map_or(IntegralSettingsMsg::OFF, |s| {
                IntegralSettingsMsg {
                    gain: s.gain,
                    period: s.period,
                    damping: s.damping,
                    tip_gain: controller.tip_gain.unwrap_or(0.0),
                }
            }),
            sensing: match &controller.sensing {
                Sensing::Sensors(sensors, settings) => SensingMsg::of(sensors, settings),
                // `run` refuses the shapes' fit of an exact state in PIL.
                Sensing::State | Sensing::Shapes(_) => SensingMsg::STATE,
            },
        };
        self.exchange(&request).map(|_| ())
    }

    /// Writes `request` and waits for its answer (spinning briefly, then sleeping between
    /// looks), until the board answers or QEMU exits.
    fn exchange(&mut self, request: &Request<N>) -> Result<Answer, LinkError> {
        // SAFETY: the bridge is the request slot's only writer, and the board reads it only
        // after it is published.
        #[allow(unsafe_code)]
        unsafe {
            self.mailbox().request.write(|r| r.clone_from(request));
        }
        loop {
            if let Ok(Some((seq, answer))) = self.mailbox().answer.read_new(self.seen, |a| *a) {
                self.seen = seq;
                return match Code::try_from(answer.code) {
                    Ok(Code::Ok) => Ok(answer),
                    code => Err(LinkError::Ipc(format!(
                        "the board refused request {} ({})",
                        request.seq,
                        code.map_or("unknown answer code", Code::meaning)
                    ))),
                };
            }
            if let Some(status) = self.emulator.exited() {
                let fault = self.fault().map(|f| format!("{}; ", f.fault));
                return Err(LinkError::PeerDied(format!(
                    "{}{QEMU} exited: {status}",
                    fault.unwrap_or_default()
                )));
            }
            std::thread::sleep(LOOK);
        }
    }

    /// The board's fault record, if its HardFault handler wrote one.
    fn fault(&self) -> Option<BoardMsg> {
        match self.mailbox().fault.read_new(0, |f| *f) {
            Ok(Some((_, fault))) => Some(BoardMsg {
                fault,
                ..BoardMsg::empty(BoardMsg::FAULT)
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use controller::law::ArmState;
    use wire::mailbox::{Command as BoardCommand, IntegralSettingsMsg, Request, SensingMsg};
    use wire::mailbox::{SettingsMsg, TaskKind, TaskMsg};

    use super::{BoardLink, Features, firmware};

    /// The board's default grid, whose firmware re-designs anytime.
    const N: usize = 25;

    /// The straight arm at rest, on the board's grid.
    fn straight() -> ArmState<f32, N> {
        let mut state = ArmState::ZERO;
        for (i, p) in state.positions.iter_mut().enumerate() {
            *p = [0.2 * (i + 1) as f32 / N as f32, 0.0];
        }
        state
    }

    fn configure() -> Box<Request<N>> {
        let mut request = Box::new(Request::EMPTY);
        request.command = BoardCommand::Configure.into();
        request.settings = SettingsMsg {
            hill: 1,
            anytime: 1,
            couple_weight: 1e4,
            strength: 1.0,
            integral: IntegralSettingsMsg::OFF,
            sensing: SensingMsg::STATE,
        };
        request
    }

    /// A set-up that arrives while an anytime re-design runs (on the law's model, which the
    /// set-up rebuilds) waits for it to end, and the board then serves the new run as a fresh
    /// one: its first phase designed at once, no hand-over of the old re-design in effect.
    #[test]
    #[ignore = "builds the firmware and runs QEMU (cargo xtask test runs it)"]
    fn a_setup_waits_for_the_running_redesign() {
        // A board that never answers the set-up would keep `exchange` waiting: the run has a
        // minute (it takes about a second), then fails.
        let (done, finished) = std::sync::mpsc::channel();
        let run = std::thread::spawn(move || {
            set_up_twice();
            let _ = done.send(());
        });
        let answered = finished.recv_timeout(std::time::Duration::from_secs(60));
        if answered.is_err() && !run.is_finished() {
            panic!("the board did not answer within a minute");
        }
        run.join().expect("the run's checks hold");
    }

    /// Two rounds of a set-up, a first phase and a switch to a second, which starts a
    /// re-design; the second set-up arrives while it runs.
    fn set_up_twice() {
        let features = Features {
            anytime: true,
            ..Features::NONE
        };
        let elf = firmware(None, N, features).expect("the firmware builds");
        let tag = format!("setup-wait-{}", std::process::id());
        let mut board = BoardLink::<N>::start(&elf, &tag).expect("the board boots");
        let mut step = Box::new(Request::EMPTY);
        step.command = BoardCommand::Step.into();
        step.state = straight();
        let reach = |point: [f32; 2]| TaskMsg {
            kind: TaskKind::Reach.into(),
            point,
            radius: 0.0,
        };
        let mut seq = 0;
        let mut exchange = |board: &mut BoardLink<N>, request: &mut Request<N>| {
            seq += 1;
            request.seq = seq;
            board.exchange(request).expect("the board answers")
        };
        for round in 0..2 {
            // Answered (`exchange` fails on a refusal); the second set-up arrives while the
            // first round's re-design runs and waits for it to end its start under way (the
            // answer's count of the instructions waited: measured 4,638,488; the bound,
            // 464,000, is 10× below).
            let waited = exchange(&mut board, &mut configure()).period_instructions;
            println!("round {round}: the set-up waited {waited} instructions");
            if round == 0 {
                assert_eq!(waited, 0);
            } else {
                assert!(
                    waited > 464_000,
                    "round {round}: the set-up waited {waited}"
                );
            }
            // The first phase is designed at once, before its first step.
            step.phase = 0;
            step.task = reach([0.1, 0.1]);
            let first = exchange(&mut board, &mut step);
            assert_eq!(
                (first.design.done, first.design.last),
                (1, 1),
                "round {round}"
            );
            // The second is a re-design in the background: its first step answers on the
            // last design and gives the rest of its period's budget to the re-design.
            step.phase = 1;
            step.task = reach([0.05, 0.15]);
            let switch = exchange(&mut board, &mut step);
            assert_eq!(switch.design.done, 0, "round {round}: no design yet");
            assert!(
                switch.period_instructions > 80_000,
                "round {round}: the re-design ran in the period's rest ({} instructions)",
                switch.period_instructions
            );
        }
        board.stop().expect("the board stops");
    }
}
