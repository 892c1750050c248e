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

/// The object selector's own state. It outlives a frame because choosing "load mesh…" changes
/// nothing until a path is loaded: the choice has to stay on the mesh meanwhile, which the
/// settings (still on the old shape) cannot remember.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSelector {
    choice: ObjectChoice,
    /// The path being typed; filled in when the viewer starts on a mesh.
    pub mesh_path: String,
}

impl ObjectSelector {
    /// A selector showing `shape`.
    pub fn new(shape: &ObjectShape) -> Self {
        let mesh_path = match shape {
            ObjectShape::Mesh(path) => path.display().to_string(),
            _ => String::new(),
        };
        Self {
            choice: ObjectChoice::of(shape),
            mesh_path,
        }
    }

    /// What the selector shows.
    pub fn choice(&self) -> ObjectChoice {
        self.choice
    }

    /// Selects `choice`; a built-in shape takes effect at once (the shape returned), a mesh
    /// only when [`ObjectSelector::load`] is asked for.
    pub fn pick(&mut self, choice: ObjectChoice) -> Option<ObjectShape> {
        self.choice = choice;
        (choice != ObjectChoice::Mesh).then(|| choice.shape(""))
    }

    /// The mesh at the typed path, or `None` while no path is typed.
    pub fn load(&self) -> Option<ObjectShape> {
        (self.choice == ObjectChoice::Mesh && !self.mesh_path.trim().is_empty())
            .then(|| ObjectChoice::Mesh.shape(&self.mesh_path))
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

    #[test]
    fn choosing_a_mesh_waits_for_a_path_and_stays_chosen_meanwhile() {
        let mut selector = ObjectSelector::new(&ObjectShape::Sphere);
        assert_eq!(selector.pick(ObjectChoice::Mesh), None);
        // The next frame still shows the mesh choice and its path field.
        assert_eq!(selector.choice(), ObjectChoice::Mesh);
        assert_eq!(selector.load(), None);
        selector.mesh_path = " cup.obj ".into();
        assert_eq!(
            selector.load(),
            Some(ObjectShape::Mesh(PathBuf::from("cup.obj")))
        );
        assert_eq!(selector.pick(ObjectChoice::Box), Some(ObjectShape::Box));
        assert_eq!(selector.load(), None);
        let started_on_a_mesh = ObjectSelector::new(&ObjectShape::Mesh("mug.glb".into()));
        assert_eq!(started_on_a_mesh.choice(), ObjectChoice::Mesh);
        assert_eq!(started_on_a_mesh.mesh_path, "mug.glb");
    }
}
