//! Scenarios (§IX-B): iterative planning and execution in closed loop with the MuJoCo testbed,
//! and friction estimation from the observed slip (the paper's open problem 6).
//!
//! The loop: measure `r_fᴮ` → plan at the current μ estimate → execute in MuJoCo at μ_true →
//! measure → (estimate μ) → replan from the measured grasp, until within tolerance or
//! `max_iterations`. See [`Scenario`] for the file schema and [`run`] for the loop.

mod batch;
mod config;
mod estimate;
mod learn;
mod runner;
mod survey;
mod world;

pub use batch::{BatchReport, Spread, fold_batch, run_batch, run_batch_with};
pub use config::{BatchSettings, Estimator, FirstShot, GUARD_GAMMA, Scenario, SurveySettings};
pub use estimate::{MuEstimate, estimate_contact, estimate_mu};
pub use learn::{ContactFit, TorsionPrior, fit_mu_c};
pub use runner::{
    BestEffort, Guard, IterationRecord, LoopObserver, ScenarioReport, Verdict, run, run_warm,
};
pub use survey::{SurveyReport, SurveyTrial, run_survey, survey_trial};
pub use world::WorldErrors;
