//! The inspector's settings, kept between runs in eframe's storage (a RON file in the
//! platform's data folder): views, conventions, line options, panels, the comparison's
//! methods and the recent files. Unknown or missing fields fall back to their defaults, so
//! a settings file from another version never stops the app.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tbn_core::TangentMethod;
use tbn_render::{LineOptions, View};

/// How many recent files are remembered.
pub const RECENT: usize = 10;

/// Everything the user can set that should survive a restart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The 3D view.
    #[serde(with = "view_by_name")]
    pub view: View,
    /// Read normal maps green-down (DirectX).
    pub flip_green: bool,
    /// Rebuild z from x and y (two-channel maps).
    pub two_channel: bool,
    /// Multiplier of every material's normal scale.
    pub normal_scale: f32,
    /// Reinterpret the file's UVs with the other vertical origin (v → 1 − v), tangents
    /// recomputed: what the asset looks like to a tool with the opposite convention. Not
    /// persisted: every file opens as it says.
    #[serde(skip)]
    pub flip_v: bool,
    /// T/B/N lines on.
    pub lines_on: bool,
    /// Draw tangents.
    pub line_tangent: bool,
    /// Draw bitangents.
    pub line_bitangent: bool,
    /// Draw normals.
    pub line_normal: bool,
    /// Line length, fraction of the bounding radius.
    pub line_length: f32,
    /// Every n-th vertex.
    pub line_every: usize,
    /// Colour by handedness.
    pub line_handedness: bool,
    /// Draw the back faces of single-sided glTF materials too (an engine hides them).
    pub show_back_faces: bool,
    /// The texture panel is open.
    pub texture_panel: bool,
    /// Show the base colour instead of the normal map in the texture panel.
    pub texture_base_colour: bool,
    /// Texture panel zoom (1 = the whole image in 360 points, or in a narrower panel).
    pub texture_zoom: f32,
    /// Draw the decoded normal of each texel as an arrow when zoomed in enough.
    pub texel_arrows: bool,
    /// Top of the method-diff heat scale, degrees (`None`: the largest angle where the
    /// signs agree).
    pub diff_top_deg: Option<f32>,
    /// Split line of the live comparison, 0..1 from the left.
    pub split: f32,
    /// Comparison method A (`None`: the tangents as loaded).
    #[serde(with = "optional_method_by_name")]
    pub cmp_a: Option<TangentMethod>,
    /// Comparison reference B.
    #[serde(with = "method_by_name")]
    pub cmp_b: TangentMethod,
    /// The seam doctor is on: seams measured, ranked and coloured by their jump.
    pub seams: bool,
    /// The tangents the seam doctor measures (`None`: the tangents as loaded).
    #[serde(with = "optional_method_by_name")]
    pub seams_method: Option<TangentMethod>,
    /// The mip level the seam doctor samples (0: up close).
    pub seams_mip: u32,
    /// Recently opened files, newest first.
    pub recent: Vec<PathBuf>,
}

impl Default for Settings {
    fn default() -> Self {
        let lines = LineOptions::default();
        Settings {
            view: View::Lit,
            flip_green: false,
            two_channel: false,
            normal_scale: 1.0,
            flip_v: false,
            lines_on: false,
            line_tangent: lines.tangent,
            line_bitangent: lines.bitangent,
            line_normal: lines.normal,
            line_length: lines.length,
            line_every: lines.every,
            line_handedness: lines.handedness,
            show_back_faces: false,
            texture_panel: false,
            texture_base_colour: false,
            texture_zoom: 1.0,
            texel_arrows: true,
            diff_top_deg: None,
            split: 0.5,
            cmp_a: None,
            cmp_b: TangentMethod::MikkTSpace,
            seams: false,
            seams_method: None,
            seams_mip: 0,
            recent: Vec::new(),
        }
    }
}

impl Settings {
    /// The line options for the renderer, restricted to `primitive` (upload order) if set.
    pub fn line_options(&self, primitive: Option<usize>) -> LineOptions {
        LineOptions {
            tangent: self.line_tangent,
            bitangent: self.line_bitangent,
            normal: self.line_normal,
            length: self.line_length,
            every: self.line_every.max(1),
            handedness: self.line_handedness,
            primitive,
        }
    }

    /// Puts `path` first in the recent files (once), keeping [`RECENT`].
    pub fn remember(&mut self, path: &Path) {
        self.recent.retain(|p| p != path);
        self.recent.insert(0, path.to_path_buf());
        self.recent.truncate(RECENT);
    }
}

/// Views and methods are stored by their names ([`View::name`], [`TangentMethod::name`]);
/// a name from another version that no longer parses falls back to the default.
mod view_by_name {
    use serde::{Deserialize, Deserializer, Serializer};
    use tbn_render::View;

    pub fn serialize<S: Serializer>(v: &View, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(v.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<View, D::Error> {
        let name = String::deserialize(d)?;
        Ok(name.parse().unwrap_or(View::Lit))
    }
}

mod method_by_name {
    use serde::{Deserialize, Deserializer, Serializer};
    use tbn_core::TangentMethod;

    pub fn serialize<S: Serializer>(m: &TangentMethod, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(m.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<TangentMethod, D::Error> {
        let name = String::deserialize(d)?;
        Ok(name.parse().unwrap_or(TangentMethod::MikkTSpace))
    }
}

/// `None` (the tangents as loaded) is stored as the empty name.
mod optional_method_by_name {
    use serde::{Deserialize, Deserializer, Serializer};
    use tbn_core::TangentMethod;

    pub fn serialize<S: Serializer>(m: &Option<TangentMethod>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(m.map_or("", TangentMethod::name))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<TangentMethod>, D::Error> {
        let name = String::deserialize(d)?;
        Ok(name.parse().ok())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_round_trip_and_tolerate_unknown_and_missing_fields() {
        let mut s = Settings {
            view: View::MethodDiff,
            cmp_a: Some(TangentMethod::Seed),
            cmp_b: TangentMethod::MikkTSpaceReference,
            flip_green: true,
            ..Default::default()
        };
        s.remember(Path::new("/a.gltf"));
        let json = serde_json::to_string(&s).expect("serialises");
        let back: Settings = serde_json::from_str(&json).expect("deserialises");
        assert_eq!(back, s);
        // Another version's file: an unknown view, an unknown field, most fields missing.
        let old: Settings =
            serde_json::from_str(r#"{"view":"hologram","future":1,"flip_green":true}"#)
                .expect("tolerated");
        assert_eq!(old.view, View::Lit);
        assert!(old.flip_green);
        assert_eq!(old.cmp_b, TangentMethod::MikkTSpace);
    }

    #[test]
    fn recent_files_are_unique_newest_first_and_bounded() {
        let mut s = Settings::default();
        for k in 0..15 {
            s.remember(Path::new(&format!("/f{k}.glb")));
        }
        s.remember(Path::new("/f10.glb"));
        assert_eq!(s.recent.len(), RECENT);
        assert_eq!(s.recent[0], Path::new("/f10.glb"));
        assert_eq!(s.recent[1], Path::new("/f14.glb"));
        assert_eq!(
            s.recent.iter().filter(|p| p.ends_with("f10.glb")).count(),
            1
        );
    }
}
