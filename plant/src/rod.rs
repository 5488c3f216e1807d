//! The rod: state, configuration and position-Verlet time stepping.

use controller::ArmParams;
use controller::groups::{GROUPS, LONGITUDINAL};
use controller::math::{DIM, Rotation, Vector, WRENCH, Wrench};
use controller::model::{
    self, Activations, ElementProps, Hill, MUSCLES, NodeProps, VoronoiProps, geometry, muscle,
    operator, strain,
};

use crate::hill::HillBatch;
use crate::rotation::rotate_all;
use crate::{Damping, Disc, PlantError};

/// How far from the base (in rest lengths) a node may wander before the run counts as a
/// blow-up: the arm cannot reach beyond `L0` plus its stretch.
const RUNAWAY_REACH: f64 = 10.0;
/// Steps between re-deriving the directors from the angles with `sin_cos`, which bounds the
/// round-off drift of the incremental rotations (see [`Rod::step`]).
const RESYNC_EVERY: u64 = 4096;

/// Settings of a simulation. SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    /// The arm and its muscles.
    pub arm: ArmParams,
    /// Number of elements `N` (at least 2). Default 100.
    pub elements: usize,
    /// Time step `Δt`, s. Default [`PlantConfig::DT`].
    pub dt: f64,
    /// Dissipation. Default a uniform decay rate of 8 s⁻¹.
    pub damping: Damping,
    /// External force on the tip node, N (lab frame). Default zero.
    pub tip_force: Vector<f64>,
    /// External couple on the last element, N·m (counter-clockwise positive). Default zero.
    pub tip_couple: f64,
    /// A rigid disc to touch (the grasp). Default none.
    pub disc: Option<Disc>,
}

impl PlantConfig {
    /// The default time step `Δt`, s: the paper's 1e-5, the plant's, `plant simulate`'s and
    /// a scenario's.
    pub const DT: f64 = 1e-5;
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            arm: ArmParams::default(),
            elements: controller::ELEMENTS,
            dt: Self::DT,
            damping: Damping::default(),
            tip_force: [0.0; DIM],
            tip_couple: 0.0,
            disc: None,
        }
    }
}

/// The dynamic state of the rod (see the controller crate's index spaces).
#[derive(Clone, Debug, PartialEq)]
pub struct RodState {
    /// Positions of the free nodes (node 1 … N), m.
    pub positions: Vec<Vector<f64>>,
    /// Velocities of the free nodes, m/s.
    pub velocities: Vec<Vector<f64>>,
    /// Element angles θ (rad, counter-clockwise from lab x).
    pub thetas: Vec<f64>,
    /// Element angular velocities, rad/s.
    pub omegas: Vec<f64>,
}

impl RodState {
    /// The straight rod at rest along +x.
    pub fn straight(arm: &ArmParams, elements: usize) -> Self {
        Self {
            positions: (0..elements)
                .map(|i| [geometry::node_s(arm, elements, i), 0.0])
                .collect(),
            velocities: vec![[0.0; DIM]; elements],
            thetas: vec![0.0; elements],
            omegas: vec![0.0; elements],
        }
    }
}

/// Kinetic and elastic energy, J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energy {
    /// `Σ ½ m v² + Σ ½ J ω²`.
    pub kinetic: f64,
    /// The discrete `V(q)` of the controller's model.
    pub elastic: f64,
}

impl Energy {
    /// Kinetic plus elastic energy, J.
    pub fn total(&self) -> f64 {
        self.kinetic + self.elastic
    }
}

/// The discrete arm's per-point fields at the plant's run-time size: the owned counterpart
/// of a `controller::model::Model`'s arrays, built by the same `model::fill_fields`.
#[derive(Clone, Debug)]
struct Fields {
    nodes: Vec<NodeProps<f64>>,
    elements: Vec<ElementProps<f64>>,
    voronoi: Vec<VoronoiProps<f64>>,
    element_profiles: Vec<[f64; MUSCLES]>,
    voronoi_profiles: Vec<[f64; MUSCLES]>,
}

impl Fields {
    /// The fields of an `n`-element rod with the (validated) parameters `arm`.
    fn new(arm: &ArmParams, n: usize) -> Self {
        let mut f = Self {
            nodes: vec![NodeProps::ZERO; n],
            elements: vec![ElementProps::ZERO; n],
            voronoi: vec![VoronoiProps::ZERO; n],
            element_profiles: vec![[0.0; MUSCLES]; n],
            voronoi_profiles: vec![[0.0; MUSCLES]; n],
        };
        model::fill_fields(
            arm,
            model::FieldsMut {
                nodes: &mut f.nodes,
                elements: &mut f.elements,
                voronoi: &mut f.voronoi,
                element_profiles: &mut f.element_profiles,
                voronoi_profiles: &mut f.voronoi_profiles,
            },
        );
        f
    }
}

/// The simulated arm.
#[derive(Clone, Debug)]
pub struct Rod {
    config: PlantConfig,
    ds: f64,
    fields: Fields,
    hill: Hill<f64>,
    /// `Δt/m` per free node and `Δt/J` per element.
    node_kick: Vec<f64>,
    element_kick: Vec<f64>,
    /// `e^(−γΔt)` per free node and per element.
    node_decay: Vec<f64>,
    element_decay: Vec<f64>,
    stable_dt: f64,

    state: RodState,
    /// Directors at the last force evaluation (half step); see [`Rod::step`].
    directors: Vec<Rotation<f64>>,
    /// Whether `directors` hold the previous half step's angles, so that the next one is a
    /// rotation by `Δt ω` away; false after construction or a new state.
    directors_valid: bool,
    time: f64,
    steps: u64,
    activations: Activations<f64>,
    active: bool,
    element_weights: Vec<[f64; GROUPS]>,
    voronoi_weights: Vec<[f64; GROUPS]>,
    max_penetration: f64,

    nu: Vec<Vector<f64>>,
    kappa: Vec<f64>,
    nu_rate: Vec<Vector<f64>>,
    kappa_rate: Vec<f64>,
    stress: Vec<Vector<f64>>,
    couple: Vec<f64>,
    force: Vec<Wrench<f64>>,
    hill_batch: HillBatch,
}

impl Rod {
    /// Validates the configuration and builds the straight rod at rest.
    pub fn new(config: PlantConfig) -> Result<Self, PlantError> {
        config.arm.validate()?;
        geometry::check_elements(config.elements)?;
        if !(config.dt.is_finite() && config.dt > 0.0) {
            return Err(PlantError::Config(format!(
                "the time step must be positive, got {} s",
                config.dt
            )));
        }
        if !config.damping.is_valid() {
            return Err(PlantError::Config(
                "the damping must be finite and non-negative".into(),
            ));
        }
        if !(config.tip_force.iter().all(|f| f.is_finite()) && config.tip_couple.is_finite()) {
            return Err(PlantError::Config("the tip load must be finite".into()));
        }
        if config.disc.is_some_and(|d| !d.is_valid()) {
            return Err(PlantError::Config(
                "the disc needs a finite centre, a positive radius and stiffness, and a \
                 non-negative damping"
                    .into(),
            ));
        }
        let (arm, n, dt) = (&config.arm, config.elements, config.dt);
        let fields = Fields::new(arm, n);
        let (nodes, elements) = (&fields.nodes, &fields.elements);
        let ds = geometry::rest_length(arm, n);
        let node_decay = nodes
            .iter()
            .map(|p| (-config.damping.rate(p.mass, p.length) * dt).exp())
            .collect();
        let element_decay = elements
            .iter()
            .map(|e| (-config.damping.rate(e.inertia, ds) * dt).exp())
            .collect();
        let stable_dt = stable_dt(ds, nodes, elements, &fields.voronoi, config.disc.as_ref());
        let state = RodState::straight(arm, n);
        let hill_batch = HillBatch::new(&fields.elements, &fields.voronoi);
        Ok(Self {
            ds,
            node_kick: nodes.iter().map(|p| dt / p.mass).collect(),
            element_kick: elements.iter().map(|e| dt / e.inertia).collect(),
            node_decay,
            element_decay,
            stable_dt,
            hill: Hill::new(&arm.muscles.hill),
            fields,
            directors: vec![[1.0, 0.0]; n],
            directors_valid: false,
            time: 0.0,
            steps: 0,
            activations: [0.0; MUSCLES],
            active: false,
            element_weights: vec![[0.0; GROUPS]; n],
            voronoi_weights: vec![[0.0; GROUPS]; n],
            max_penetration: 0.0,
            nu: vec![[1.0, 0.0]; n],
            kappa: vec![0.0; n],
            nu_rate: vec![[0.0; DIM]; n],
            kappa_rate: vec![0.0; n],
            stress: vec![[0.0; DIM]; n],
            couple: vec![0.0; n],
            force: vec![[0.0; WRENCH]; n],
            hill_batch,
            state,
            config,
        })
    }

    /// The configuration the rod was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// Number of elements.
    pub fn elements(&self) -> usize {
        self.config.elements
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken since construction.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The current state. Its buffers keep their addresses for the rod's life (nothing
    /// reallocates them; [`Rod::set_state`] copies into them), so a view of them stays valid
    /// while the rod lives (the Python package's arrays read them without a copy).
    pub fn state(&self) -> &RodState {
        &self.state
    }

    /// Tip position (last node), m.
    pub fn tip(&self) -> Vector<f64> {
        self.state.positions[self.config.elements - 1]
    }

    /// The activations in force.
    pub fn activations(&self) -> Activations<f64> {
        self.activations
    }

    /// Largest overlap with the disc seen so far, m (0 without a disc).
    pub fn max_penetration(&self) -> f64 {
        self.max_penetration
    }

    /// The plant's estimate of the largest stable time step, s: `2/ω_max` with `ω_max` the
    /// largest of the elements' axial, shear, rotational and contact frequencies.
    pub fn stable_dt(&self) -> f64 {
        self.stable_dt
    }

    /// Replaces the state (for example an initial deflection or velocity field). Rejects
    /// wrong sizes and non-finite entries.
    pub fn set_state(&mut self, state: RodState) -> Result<(), PlantError> {
        let n = self.config.elements;
        let sizes = [
            state.positions.len(),
            state.velocities.len(),
            state.thetas.len(),
            state.omegas.len(),
        ];
        if sizes.iter().any(|&len| len != n) {
            return Err(PlantError::State(format!(
                "sizes {sizes:?}, expected {n} free nodes and {n} elements"
            )));
        }
        let finite = state
            .positions
            .iter()
            .chain(&state.velocities)
            .flatten()
            .chain(&state.thetas)
            .chain(&state.omegas)
            .all(|x| x.is_finite());
        if !finite {
            return Err(PlantError::State("a non-finite entry".into()));
        }
        // In place: the state's buffers keep their addresses for the rod's life.
        let s = &mut self.state;
        s.positions.copy_from_slice(&state.positions);
        s.velocities.copy_from_slice(&state.velocities);
        s.thetas.copy_from_slice(&state.thetas);
        s.omegas.copy_from_slice(&state.omegas);
        self.directors_valid = false;
        Ok(())
    }

    /// Sets the twelve activations (held until the next call). Each must be finite and in
    /// [0, 1]; on error nothing changes.
    pub fn set_activations(&mut self, u: Activations<f64>) -> Result<(), PlantError> {
        if let Some((index, &value)) = u
            .iter()
            .enumerate()
            .find(|(_, a)| !(a.is_finite() && (0.0..=1.0).contains(*a)))
        {
            return Err(PlantError::Activation { index, value });
        }
        self.activations = u;
        self.active = u.iter().any(|&a| a > 0.0);
        for (w, p) in self
            .element_weights
            .iter_mut()
            .zip(&self.fields.element_profiles)
        {
            *w = muscle::group_weights(p, &u);
        }
        for (w, p) in self
            .voronoi_weights
            .iter_mut()
            .zip(&self.fields.voronoi_profiles)
        {
            *w = muscle::group_weights(p, &u);
        }
        self.hill_batch
            .activate(&self.element_weights, &self.voronoi_weights);
        Ok(())
    }

    /// Kinetic and elastic energy of the current state.
    pub fn energy(&self) -> Energy {
        let s = &self.state;
        let kinetic = 0.5
            * (s.velocities
                .iter()
                .zip(&self.fields.nodes)
                .map(|(v, p)| p.mass * (v[0] * v[0] + v[1] * v[1]))
                .sum::<f64>()
                + s.omegas
                    .iter()
                    .zip(&self.fields.elements)
                    .map(|(w, e)| e.inertia * w * w)
                    .sum::<f64>());
        let (nu, kappa) = self.strains();
        let elastic = strain::elastic_energy(
            self.ds,
            &self.fields.elements,
            &self.fields.voronoi,
            &nu,
            &kappa,
        );
        Energy { kinetic, elastic }
    }

    /// Strains of the current state: `(ν1, ν2)` per element and `κ` (m⁻¹) per Voronoi point.
    pub fn strains(&self) -> (Vec<Vector<f64>>, Vec<f64>) {
        let n = self.config.elements;
        let (mut nu, mut kappa) = (vec![[0.0; DIM]; n], vec![0.0; n]);
        self.strains_into(&mut nu, &mut kappa);
        (nu, kappa)
    }

    /// The current state's strains into `nu` and `kappa`; returns the state's directors.
    fn strains_into(&self, nu: &mut [Vector<f64>], kappa: &mut [f64]) -> Vec<Rotation<f64>> {
        let mut directors = vec![[0.0; DIM]; self.config.elements];
        strain::directors(&self.state.thetas, &mut directors);
        strain::strains(
            self.ds,
            &self.fields.voronoi,
            &self.state.positions,
            &directors,
            &self.state.thetas,
            nu,
            kappa,
        );
        directors
    }

    /// The muscles' stress at the current state and activations, alone (without the elastic
    /// stress): the tension `n1` they add per element (N, along the element's director `a`;
    /// positive pulls) and the couple `m` per Voronoi point (N·m, counter-clockwise positive),
    /// with Hill's factors at the state's strains and rates. What another simulator's rod needs
    /// to be driven by this arm's muscles (the Python package's PyElastica forcing). Leaves
    /// the rod's own stepping untouched.
    pub fn muscle_stress(&mut self) -> (Vec<f64>, Vec<f64>) {
        let (mut nu, mut kappa) = (
            std::mem::take(&mut self.nu),
            std::mem::take(&mut self.kappa),
        );
        let mut directors = self.strains_into(&mut nu, &mut kappa);
        (self.nu, self.kappa) = (nu, kappa);
        self.stress.fill([0.0; DIM]);
        self.couple.fill(0.0);
        if self.active {
            // The state's directors for the muscles, then the stepping's own back.
            std::mem::swap(&mut self.directors, &mut directors);
            self.add_muscle_stress();
            std::mem::swap(&mut self.directors, &mut directors);
        }
        (
            self.stress.iter().map(|s| s[0]).collect(),
            self.couple.clone(),
        )
    }

    /// Advances `steps` time steps; stops at the first blow-up.
    pub fn advance(&mut self, steps: u64) -> Result<(), PlantError> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    /// One position-Verlet step (drift ½Δt, kick Δt with exact damping, drift ½Δt). Returns
    /// an error, and leaves the time at the failed step, if the state became non-finite or
    /// ran away.
    ///
    /// The directors are only needed at the half step, where the forces are evaluated, and
    /// consecutive half steps are `Δt ω` apart (ω does not change between the second drift of
    /// one step and the first drift of the next), so each step rotates them once by that angle
    /// instead of evaluating `sin_cos` per element.
    pub fn step(&mut self) -> Result<(), PlantError> {
        let dt = self.config.dt;
        let half = 0.5 * dt;
        if self.directors_valid && self.steps % RESYNC_EVERY != 0 {
            rotate_all(&mut self.directors, &self.state.omegas, dt);
            self.drift(half);
        } else {
            self.drift(half);
            strain::directors(&self.state.thetas, &mut self.directors);
            self.directors_valid = true;
        }
        self.compute_forces();
        self.kick();
        let ok = self.drift(half);
        self.steps += 1;
        self.time = self.steps as f64 * dt;
        if ok {
            Ok(())
        } else {
            Err(PlantError::BlowUp {
                time: self.time,
                dt,
                stable_dt: self.stable_dt,
            })
        }
    }

    /// Moves positions and angles by `h` times their rates; returns whether the state stays
    /// finite and within reach.
    ///
    /// The checks are flags or-ed over the points, not a running maximum or sum, so that the
    /// loops carry no chain of dependent floating-point operations and the compiler
    /// vectorises them.
    fn drift(&mut self, h: f64) -> bool {
        let s = &mut self.state;
        let limit = RUNAWAY_REACH * self.config.arm.rest_length;
        let limit2 = limit * limit;
        let mut away = false;
        for (r, v) in s.positions.iter_mut().zip(&s.velocities) {
            r[0] += h * v[0];
            r[1] += h * v[1];
            away |= r[0] * r[0] + r[1] * r[1] > limit2;
        }
        let mut finite = true;
        for (theta, &w) in s.thetas.iter_mut().zip(&s.omegas) {
            *theta += h * w;
            finite &= theta.is_finite();
        }
        !away && finite
    }

    /// Generalised forces of the current (half-step) state into `self.force`.
    fn compute_forces(&mut self) {
        strain::strains(
            self.ds,
            &self.fields.voronoi,
            &self.state.positions,
            &self.directors,
            &self.state.thetas,
            &mut self.nu,
            &mut self.kappa,
        );
        strain::elastic_stress(
            &self.fields.elements,
            &self.fields.voronoi,
            &self.nu,
            &self.kappa,
            &mut self.stress,
            &mut self.couple,
        );
        if self.active {
            self.add_muscle_stress();
        }
        operator::generalised_force(
            self.ds,
            &self.directors,
            &self.nu,
            &self.stress,
            &self.couple,
            &mut self.force,
        );
        let n = self.config.elements;
        let tip = &mut self.force[n - 1];
        tip[0] += self.config.tip_force[0];
        tip[1] += self.config.tip_force[1];
        tip[2] += self.config.tip_couple;
        if let Some(disc) = self.config.disc {
            let s = &self.state;
            for ((f, p), (r, v)) in self
                .force
                .iter_mut()
                .zip(&self.fields.nodes)
                .zip(s.positions.iter().zip(&s.velocities))
            {
                let (fc, depth) = disc.force(*r, *v, p.radius, p.length);
                f[0] += fc[0];
                f[1] += fc[1];
                self.max_penetration = self.max_penetration.max(depth);
            }
        }
    }

    /// Adds the muscles' stress at the current activations to `stress` and `couple`, with
    /// the strains `nu`, `kappa` and the `directors` of the state.
    fn add_muscle_stress(&mut self) {
        let hill = self.hill;
        let n = self.config.elements;
        if hill.enabled {
            strain::strain_rates(
                self.ds,
                &self.fields.voronoi,
                &self.state.velocities,
                &self.directors,
                &self.state.omegas,
                &self.nu,
                &mut self.nu_rate,
                &mut self.kappa_rate,
            );
            let field = muscle::StrainField {
                nu: &self.nu[..n],
                kappa: &self.kappa[..n],
                nu_rate: &self.nu_rate[..n],
                kappa_rate: &self.kappa_rate[..n],
            };
            self.hill_batch.evaluate(&hill, &field);
        }
        for j in 0..n {
            // A group without activation at a point contributes nothing: its factor is 0.
            let w = self.element_weights[j];
            let factors = if hill.enabled {
                self.hill_batch.element(j)
            } else {
                [1.0; GROUPS]
            };
            self.stress[j][0] += muscle::tension(w, factors);

            let w = self.voronoi_weights[j];
            let lever = self.fields.voronoi[j].muscle_lever;
            let factors = if hill.enabled {
                self.hill_batch.voronoi(j)
            } else {
                [1.0; LONGITUDINAL]
            };
            self.couple[j] += muscle::couple(lever, w, factors);
        }
    }

    /// Velocity kick with the forces in `self.force`, then the exact damping decay.
    fn kick(&mut self) {
        let s = &mut self.state;
        for (((v, f), &k), &d) in s
            .velocities
            .iter_mut()
            .zip(&self.force)
            .zip(&self.node_kick)
            .zip(&self.node_decay)
        {
            v[0] = (v[0] + k * f[0]) * d;
            v[1] = (v[1] + k * f[1]) * d;
        }
        for (((w, f), &k), &d) in s
            .omegas
            .iter_mut()
            .zip(&self.force)
            .zip(&self.element_kick)
            .zip(&self.element_decay)
        {
            *w = (*w + k * f[2]) * d;
        }
    }
}

/// `2/ω_max` over the elements: axial/shear `2√(k/m)` with `k = max(EA, GA)/Δs` and `m` the
/// lighter end node, rotational `√((GA Δs + 4EI/Δs)/J)`, and contact `√(kℓ/m)` per node.
fn stable_dt(
    ds: f64,
    nodes: &[NodeProps<f64>],
    elements: &[ElementProps<f64>],
    voronoi: &[VoronoiProps<f64>],
    disc: Option<&Disc>,
) -> f64 {
    let mut omega_max = 0.0f64;
    for (j, e) in elements.iter().enumerate() {
        let mut m = nodes[j].mass;
        if j > 0 {
            m = m.min(nodes[j - 1].mass);
        }
        let k = e.axial_stiffness.max(e.shear_stiffness) / ds;
        omega_max = omega_max.max(2.0 * (k / m).sqrt());
        let bend = voronoi[j].bend_stiffness / voronoi[j].length
            + voronoi
                .get(j + 1)
                .map_or(0.0, |v| v.bend_stiffness / v.length);
        let k_rot = e.shear_stiffness * ds + 2.0 * bend;
        omega_max = omega_max.max((k_rot / e.inertia).sqrt());
    }
    if let Some(d) = disc {
        for p in nodes {
            omega_max = omega_max.max((d.stiffness * p.length / p.mass).sqrt());
        }
    }
    2.0 / omega_max
}
