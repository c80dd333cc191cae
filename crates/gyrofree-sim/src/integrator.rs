//! The rigid-body integrators (THEORY §7).

use crate::scenario::{Frame, Load, LoadKind, RigidBody, Scheme};
use gyrofree_so3::{Mat3, Rotation, Vec3, hat, roots::symmetric_eigen};

/// State of the body at one step. The rotation is carried as the body momentum `Π = J ω`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Time, s.
    pub t: f64,
    /// Orientation (body → space).
    pub orientation: Mat3,
    /// Body angular momentum `Π = J ω`.
    pub body_momentum: Vec3,
    /// Position of the centre of mass in space.
    pub position: Vec3,
    /// Velocity of the centre of mass in space.
    pub velocity: Vec3,
}

/// Exact kinematics at one step (ground truth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueState {
    /// Time, s.
    pub t: f64,
    /// Orientation Q (body → space).
    pub orientation: Mat3,
    /// Body-frame angular velocity, rad/s.
    pub omega: Vec3,
    /// Body-frame angular acceleration (Euler's equations), rad/s².
    pub alpha: Vec3,
    /// Centre-of-mass position (space), m.
    pub position: Vec3,
    /// Centre-of-mass velocity (space), m/s.
    pub velocity: Vec3,
    /// Centre-of-mass acceleration `c̈ = F/m + g` (space), m/s².
    pub acceleration: Vec3,
}

impl TrueState {
    /// `true` when every quantity of the sample is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.orientation.iter().all(|x| x.is_finite())
            && [
                self.omega,
                self.alpha,
                self.position,
                self.velocity,
                self.acceleration,
            ]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
    }

    /// `P = Ω² + hat(α)`.
    #[must_use]
    pub fn p(&self) -> Mat3 {
        gyrofree_so3::hat_squared(&self.omega) + hat(&self.alpha)
    }

    /// Body-frame specific force at body point `x` (array coordinates), with the centre of mass at
    /// `center_of_mass` and gravity `g` (space):
    ///
    /// ```text
    /// f*(X) = P (X − X_cm) + Qᵀ (c̈ − g)
    /// ```
    #[must_use]
    pub fn specific_force_at(&self, x: &Vec3, center_of_mass: &Vec3, gravity: &Vec3) -> Vec3 {
        self.p() * (x - center_of_mass)
            + self.orientation.transpose() * (self.acceleration - gravity)
    }
}

/// Initial conditions of an [`Integrator`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InitialConditions {
    /// Orientation (body → space).
    pub orientation: Rotation,
    /// Body-frame angular velocity, rad/s.
    pub omega: Vec3,
    /// Centre-of-mass velocity (space), m/s.
    pub velocity: Vec3,
}

/// Steps a rigid body under loads and gravity.
#[derive(Debug, Clone)]
pub struct Integrator {
    body: RigidBody,
    loads: Vec<Load>,
    gravity: Vec3,
    dt: f64,
    scheme: Scheme,
    /// Principal axes (columns) and moments, for the splitting scheme.
    principal_axes: Mat3,
    principal_moments: [f64; 3],
    state: State,
    /// Body torque at the current state (cached: it is needed by two consecutive steps).
    torque: Vec3,
    force: Vec3,
}

impl Integrator {
    /// A new integrator at `t = 0` from the initial orientation (body → space), body angular
    /// velocity and centre-of-mass velocity in `initial`.
    #[must_use]
    pub fn new(
        body: RigidBody,
        loads: Vec<Load>,
        gravity: Vec3,
        dt: f64,
        scheme: Scheme,
        initial: &InitialConditions,
    ) -> Self {
        let (l, mut v) = symmetric_eigen(&body.inertia);
        // A right-handed principal frame: with a reflection the exact sub-rotations would turn the
        // wrong way (the cross product changes sign).
        if v.determinant() < 0.0 {
            v.column_mut(2).neg_mut();
        }
        let state = State {
            t: 0.0,
            orientation: *initial.orientation.matrix(),
            body_momentum: body.inertia * initial.omega,
            position: Vec3::zeros(),
            velocity: initial.velocity,
        };
        let mut s = Self {
            body,
            loads,
            gravity,
            dt,
            scheme,
            principal_axes: v,
            principal_moments: l,
            state,
            torque: Vec3::zeros(),
            force: Vec3::zeros(),
        };
        (s.torque, s.force) = s.loads_at(0.0, &s.state.orientation);
        s
    }

    /// The current state.
    #[must_use]
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The body.
    #[must_use]
    pub fn body(&self) -> &RigidBody {
        &self.body
    }

    /// Body torque and spatial force at time `t` with orientation `q`.
    fn loads_at(&self, t: f64, q: &Mat3) -> (Vec3, Vec3) {
        let mut torque = Vec3::zeros();
        let mut force = Vec3::zeros();
        for l in &self.loads {
            let v = l.value(t);
            if v == Vec3::zeros() {
                continue;
            }
            match (l.kind, l.frame) {
                (LoadKind::Torque, Frame::Body) => torque += v,
                (LoadKind::Torque, Frame::Space) => torque += q.transpose() * v,
                (LoadKind::Force, Frame::Body) => force += q * v,
                (LoadKind::Force, Frame::Space) => force += v,
            }
        }
        (torque, force)
    }

    /// The exact kinematics at the current state (α from Euler's equations).
    #[must_use]
    pub fn kinematics(&self) -> TrueState {
        let s = &self.state;
        let omega = self.body.inertia_inverse * s.body_momentum;
        let alpha = self.body.inertia_inverse * (self.torque - omega.cross(&s.body_momentum));
        TrueState {
            t: s.t,
            orientation: s.orientation,
            omega,
            alpha,
            position: s.position,
            velocity: s.velocity,
            acceleration: self.force / self.body.mass + self.gravity,
        }
    }

    /// Spatial angular momentum `L = Q J ω = Q Π`.
    #[must_use]
    pub fn spatial_momentum(&self) -> Vec3 {
        self.state.orientation * self.state.body_momentum
    }

    /// Kinetic energy of rotation `½ ω·Jω`.
    #[must_use]
    pub fn rotational_energy(&self) -> f64 {
        let w = self.body.inertia_inverse * self.state.body_momentum;
        0.5 * w.dot(&self.state.body_momentum)
    }

    /// Advances one step of `dt`.
    pub fn step(&mut self) {
        let dt = self.dt;
        let t1 = self.state.t + dt;
        let m = self.body.mass;
        // Translation: velocity Verlet; the force at t₁ needs Q(t₁) for body-frame forces, so the
        // rotation goes first and the translation uses both ends' forces.
        let a0 = self.force / m + self.gravity;
        let v_half = self.state.velocity + a0 * (0.5 * dt);
        let x1 = self.state.position + v_half * dt;
        // Rotation.
        let pi_kicked = self.state.body_momentum + self.torque * (0.5 * dt);
        let q0 = self.state.orientation;
        let (q1, pi_free) = match self.scheme {
            Scheme::ExplicitLsv => {
                // ω_{n+½} = J⁻¹ exp(−Δt/2 Ω_n)(Jω_n + Δt/2 T_n)
                let omega_n = self.body.inertia_inverse * self.state.body_momentum;
                let e_half = Rotation::exp(&(omega_n * (0.5 * dt)));
                let pi_half = e_half.matrix().transpose() * pi_kicked;
                let omega_half = self.body.inertia_inverse * pi_half;
                // Q_{n+1} = Q_n exp(Δt Ω_{n+½});  Π_{n+1} = exp(−Δt Ω_{n+½})(Π_n + Δt/2 T_n) + …
                let e = Rotation::exp(&(omega_half * dt));
                (q0 * e.matrix(), e.matrix().transpose() * pi_kicked)
            }
            Scheme::SplittingDlm => self.free_rigid_body_dlm(&q0, &pi_kicked, dt),
        };
        let (torque1, force1) = self.loads_at(t1, &q1);
        let pi1 = pi_free + torque1 * (0.5 * dt);
        let a1 = force1 / m + self.gravity;
        self.state = State {
            t: t1,
            orientation: q1,
            body_momentum: pi1,
            position: x1,
            velocity: v_half + a1 * (0.5 * dt),
        };
        self.torque = torque1;
        self.force = force1;
    }

    /// The free rigid body over `h` by the DLM splitting in the principal frame: exact rotations
    /// about principal axis i with rate `Πᵢ/Iᵢ`, composed as `R₁(h/2) R₂(h/2) R₃(h) R₂(h/2) R₁(h/2)`.
    fn free_rigid_body_dlm(&self, q: &Mat3, pi: &Vec3, h: f64) -> (Mat3, Vec3) {
        let v = &self.principal_axes;
        let mut pi_p = v.transpose() * pi; // principal-frame momentum
        let mut q_p = q * v; // space ← principal
        for (axis, frac) in [(0usize, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
            let rate = pi_p[axis] / self.principal_moments[axis];
            let mut theta = Vec3::zeros();
            theta[axis] = rate * h * frac;
            let e = Rotation::exp(&theta);
            q_p *= e.matrix();
            pi_p = e.matrix().transpose() * pi_p;
        }
        (q_p * v.transpose(), v * pi_p)
    }
}
