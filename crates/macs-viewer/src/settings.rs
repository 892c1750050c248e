//! [`Settings`]: what the user asked for, and the requests it implies.
//!
//! The UI edits settings freely; each frame the app compares the requests they imply with the
//! ones last submitted and regenerates only what changed. A slider drag therefore needs no
//! "regenerate" button, and an unchanged setting never costs a synthesis.

use std::path::PathBuf;

use macs::core::action::Action;
use macs::{ObjectShape, Request, SamplerChoice};

use crate::jobs::Slot;

/// The viewer's inputs to the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The main view's mass.
    pub mass_kg: f64,
    /// The second view's mass, when compare mode is on.
    pub compare_mass_kg: Option<f64>,
    /// What the hands do (ignored along a drawn path, which says it).
    pub action: Action,
    /// Seed of both views (compare mode compares masses, not draws).
    pub seed: u64,
    /// Fast (strided) or full DDPM sampling.
    pub sampler: SamplerChoice,
    /// The object held.
    pub object: ObjectShape,
    /// A drawn path to time by mass instead of a sampled trajectory.
    pub trajectory: Option<Vec<[f64; 3]>>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            mass_kg: 0.2,
            compare_mass_kg: None,
            action: Action::Lift,
            seed: 0,
            sampler: SamplerChoice::Fast,
            object: ObjectShape::Sphere,
            trajectory: None,
        }
    }
}

/// The mass compare mode starts with: the heavy end of the paper's Fig. 1.
pub const DEFAULT_COMPARE_MASS_KG: f64 = 5.0;

impl Settings {
    /// The request of `slot`, or `None` for the compare slot when compare mode is off.
    pub fn request(&self, slot: Slot) -> Option<Request> {
        let mass_kg = match slot {
            Slot::Main => self.mass_kg,
            Slot::Compare => self.compare_mass_kg?,
        };
        Some(Request {
            mass_kg,
            action: self.action,
            seed: self.seed,
            object: self.object.clone(),
            trajectory: self.trajectory.clone(),
            sampler: self.sampler,
        })
    }

    /// A short label of a view: its mass, and the path or action.
    pub fn label(request: &Request) -> String {
        let what = match request.trajectory {
            Some(_) => "drawn path".to_string(),
            None => request.action.to_string(),
        };
        format!("{} kg · {what}", format_mass(request.mass_kg))
    }
}

/// A mass as a user reads it: three significant digits, no trailing zeros.
pub fn format_mass(mass_kg: f64) -> String {
    let digits = if mass_kg >= 10.0 {
        1
    } else if mass_kg >= 1.0 {
        2
    } else {
        3
    };
    let text = format!("{mass_kg:.digits$}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    text.to_string()
}

/// The built-in objects and "a mesh file", for the object selector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectChoice {
    /// The training sphere.
    Sphere,
    /// A 16 cm box.
    Box,
    /// A cone.
    Cone,
    /// A cylinder.
    Cylinder,
    /// An OBJ or glTF file.
    Mesh,
}

impl ObjectChoice {
    /// All choices, in the selector's order.
    pub const ALL: [ObjectChoice; 5] = [
        ObjectChoice::Sphere,
        ObjectChoice::Box,
        ObjectChoice::Cone,
        ObjectChoice::Cylinder,
        ObjectChoice::Mesh,
    ];

    /// The selector's text.
    pub fn label(self) -> &'static str {
        match self {
            ObjectChoice::Sphere => "sphere",
            ObjectChoice::Box => "box",
            ObjectChoice::Cone => "cone",
            ObjectChoice::Cylinder => "cylinder",
            ObjectChoice::Mesh => "load mesh…",
        }
    }

    /// The choice that shows `shape`.
    pub fn of(shape: &ObjectShape) -> Self {
        match shape {
            ObjectShape::Sphere => ObjectChoice::Sphere,
            ObjectShape::Box => ObjectChoice::Box,
            ObjectShape::Cone => ObjectChoice::Cone,
            ObjectShape::Cylinder => ObjectChoice::Cylinder,
            ObjectShape::Mesh(_) => ObjectChoice::Mesh,
        }
    }

    /// The shape, with `mesh_path` for [`ObjectChoice::Mesh`].
    pub fn shape(self, mesh_path: &str) -> ObjectShape {
        match self {
            ObjectChoice::Sphere => ObjectShape::Sphere,
            ObjectChoice::Box => ObjectShape::Box,
            ObjectChoice::Cone => ObjectShape::Cone,
            ObjectChoice::Cylinder => ObjectShape::Cylinder,
            ObjectChoice::Mesh => ObjectShape::Mesh(PathBuf::from(mesh_path.trim())),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn compare_mode_adds_a_request_that_differs_only_in_mass() {
        let mut settings = Settings::default();
        assert_eq!(settings.request(Slot::Compare), None);
        settings.compare_mass_kg = Some(5.0);
        let (main, compare) = (
            settings.request(Slot::Main).unwrap(),
            settings.request(Slot::Compare).unwrap(),
        );
        assert_eq!(compare.mass_kg, 5.0);
        assert_eq!(
            Request {
                mass_kg: main.mass_kg,
                ..compare
            },
            main
        );
    }

    #[test]
    fn masses_read_cleanly() {
        assert_eq!(format_mass(0.2), "0.2");
        assert_eq!(format_mass(0.175), "0.175");
        assert_eq!(format_mass(2.0), "2");
        assert_eq!(format_mass(4.9), "4.9");
        assert_eq!(format_mass(10.0), "10");
        assert_eq!(
            Settings::label(&Request::new(5.0, Action::Throw)),
            "5 kg · throw"
        );
    }

    #[test]
    fn every_object_choice_round_trips() {
        for choice in ObjectChoice::ALL {
            assert_eq!(ObjectChoice::of(&choice.shape("cup.obj")), choice);
        }
        assert_eq!(
            ObjectChoice::Mesh.shape("  cup.obj "),
            ObjectShape::Mesh(PathBuf::from("cup.obj"))
        );
    }
}
