//! Writing results to files: every writer goes through [`write_atomic`], so a crash or a kill
//! never leaves a half-written output behind.

mod atomic;
mod obj;

pub use atomic::{WriteError, check_writable, temporary_target, write_atomic};
pub use obj::mesh_to_obj;
