//! One of the paper's three models at one damping preset: the strings under the bow and what
//! they sound through. The plugin's instrument and the offline render driver both play a
//! [`Voice`], so a note rendered from the CLI is the note the plugin plays.

use super::body::DrivenBody;
use super::bow::BowInput;
use super::coupled::{Body, Coupled, CoupledError, CoupledSample, CoupledSettings};
use super::friction::FrictionLaw;
use crate::modal::asset::ValidAsset;
use crate::model::StringId;

/// Which of the paper's models plays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Ideal string with fixed ends; the bridge force is its output (section 2.1).
    Kishi,
    /// Kishi's bridge force driving the FEM body one way (the author's earlier method).
    Uncoupled,
    /// Strings and body in one system (the paper's method).
    Coupled,
}

impl Model {
    pub const ALL: [Model; 3] = [Model::Kishi, Model::Uncoupled, Model::Coupled];

    /// What the strings are joined to in this model.
    pub fn body(self) -> Body {
        match self {
            Model::Coupled => Body::Modal,
            Model::Kishi | Model::Uncoupled => Body::RigidIdeal,
        }
    }
}

/// What one sample of a voice produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VoiceSample {
    /// The bowed string: the bow point, the contact and its force on the bridge.
    pub strings: CoupledSample,
    /// Skin-normal velocity at the receiving point (m/s): the body's, or, for `kishi`, which
    /// has no body, `None`.
    pub receiver_velocity: Option<f64>,
}

impl VoiceSample {
    /// The bowed string's force on the bridge along the skin normal (N), given the string's
    /// local `axes`.
    pub fn normal_bridge_force(&self, axes: &[[f64; 3]; 3]) -> f64 {
        let [fy, fz] = self.strings.bridge_force;
        fy * axes[1][2] + fz * axes[2][2]
    }
}

/// Both strings on one model.
pub struct Voice {
    strings: Coupled,
    /// The `uncoupled` model's body, one per string, driven at that string's bridge point.
    driven: Option<[DrivenBody; 2]>,
    /// Each string's local axes (x_S, y_S, z_S) in global coordinates, to turn its bridge
    /// force into a global one.
    axes: [[[f64; 3]; 3]; 2],
    model: Model,
}

impl Voice {
    /// `model` with the strings as `settings` place them. Allocates: call off the audio
    /// thread.
    pub fn new(
        asset: &ValidAsset,
        model: Model,
        settings: &CoupledSettings,
        law: FrictionLaw,
    ) -> Result<Self, CoupledError> {
        let strings = Coupled::with_body(asset, settings, law, model.body())?;
        // Built on the same asset, the strings have already found the receiving point.
        let receiver = asset
            .receiver_point()
            .ok_or_else(|| CoupledError::Asset("no receiver point".into()))?;
        let body = asset
            .body_in(settings.medium)
            .map_err(|e| CoupledError::Asset(e.to_string()))?;
        let driven = (model == Model::Uncoupled).then(|| {
            let zeta = body.damping(settings.damping);
            StringId::BOTH.map(|st| {
                DrivenBody::new(
                    body,
                    zeta,
                    settings.sample_rate,
                    settings.body_max_hz,
                    asset.strings[st.index()].bridge_point,
                    receiver,
                    [0.0, 0.0, 1.0],
                )
            })
        });
        Ok(Self {
            strings,
            driven,
            axes: [asset.strings[0].axes, asset.strings[1].axes],
            model,
        })
    }

    pub fn model(&self) -> Model {
        self.model
    }

    /// The strings, for placing the finger, the bow and the pegs.
    pub fn strings(&self) -> &Coupled {
        &self.strings
    }

    pub fn strings_mut(&mut self) -> &mut Coupled {
        &mut self.strings
    }

    /// One sample under the bow.
    pub fn step(&mut self, bow: BowInput) -> VoiceSample {
        let o = self.strings.step(bow);
        let receiver_velocity = match (&mut self.driven, self.model) {
            (_, Model::Coupled) => Some(o.receiver_velocity),
            (Some(bodies), _) => {
                // Each body sees its own string's bridge force; only the bowed one is driven.
                let st = self.strings.bowed().index();
                let [fy, fz] = o.bridge_force;
                let ax = &self.axes[st];
                let f = [0, 1, 2].map(|c| fy * ax[1][c] + fz * ax[2][c]);
                Some(bodies[st].step(f))
            }
            (None, _) => None,
        };
        VoiceSample {
            strings: o,
            receiver_velocity,
        }
    }

    /// The bowed string's local axes (x_S, y_S, z_S) in global coordinates.
    pub fn axes(&self) -> &[[f64; 3]; 3] {
        &self.axes[self.strings.bowed().index()]
    }

    pub fn reset(&mut self) {
        self.strings.reset();
        if let Some(b) = &mut self.driven {
            b.iter_mut().for_each(|d| d.reset());
        }
    }
}
