//! # slidegrasp
//!
//! Planning and simulating dynamic in-hand sliding regrasps after Shi, Woodruff, Umbanhowar
//! and Lynch, *Dynamic In-Hand Sliding Manipulation*, IEEE T-RO 33(4), 2017.
//!
//! | module | paper |
//! |---|---|
//! | [`one_dof`] | §III: the 1-DOF example, eq. 1-5, Theorem 1 |
//! | [`friction`] | §V: ellipsoidal limit surfaces, Γ(v), G(r), the grasp limit surface |
//! | [`dynamics`] | §VI: sticking and sliding dynamics, forward and inverse, stick/slip integration |
//! | [`pinch`] | §VIII, App. B: the pinch-grasp pressure model and A(γ) |
//! | [`cli`] | the `slidegrasp` command line |
#![warn(missing_docs)]

pub mod cli;
pub mod dynamics;
pub mod error;
pub mod friction;
pub mod one_dof;
pub mod pinch;

pub use error::{Error, Result};
