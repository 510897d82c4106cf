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
//! | [`arm`] | §IX: the planar 3R arm (WAM joints 1/4/6), Table I limits |
//! | [`pinch`] | §VIII, App. B: the pinch-grasp pressure model and A(γ) |
//! | [`planning`] | §VII, §IX-A: the three-phase planner (15 variables, SQP) |
//! | [`scenario`] | §IX-B: the closed loop, μ estimation, scenario files |
//! | [`simulation`] | §IX in MuJoCo: the MJCF testbed and plan execution |
//! | [`feedback`] | §X problem 5: in-motion sensing, a force-controlled finger, slide feedback |
//! | [`study`] | §X: the error budget, each source of error swept over its levels |
//! | [`plot`] | figures (PNG, SVG) of studies |
//! | [`recording`] | Rerun recordings of the loop (an observer) |
//! | [`cli`] | the `slidegrasp` command line |
#![warn(missing_docs)]

pub mod arm;
pub mod cli;
pub mod dual;
pub mod dynamics;
pub mod error;
pub mod feedback;
pub mod friction;
pub mod one_dof;
pub mod pinch;
pub mod planning;
pub mod plot;
pub mod recording;
pub mod scenario;
pub mod simulation;
pub mod study;

pub use error::{Error, Result};
