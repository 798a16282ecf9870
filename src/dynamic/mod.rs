//! The dynamic stage: the artificial potential field and its turn-limited flight, the hybrid
//! replanner that splices a field detour around newly sensed threats, and mission
//! simulation. Works on the local plane only; uses the model and the searches.

pub mod apf;
pub mod hybrid;
pub mod mission;
