//! Helpers shared by the simulator tests (not a test itself).
#![allow(dead_code)]

use gyrofree_sim::{InitialConditions, Integrator, Load, RigidBody, Scheme};
use gyrofree_so3::{Mat3, Rotation, Vec3};

pub fn integrator(
    j: [f64; 3],
    omega0: Vec3,
    dt: f64,
    scheme: Scheme,
    loads: Vec<Load>,
) -> Integrator {
    let body = RigidBody::new(1.0, Mat3::from_diagonal(&Vec3::from(j)), Vec3::zeros()).unwrap();
    Integrator::new(
        body,
        loads,
        Vec3::zeros(),
        dt,
        scheme,
        &InitialConditions {
            orientation: Rotation::identity(),
            omega: omega0,
            velocity: Vec3::zeros(),
        },
    )
}
