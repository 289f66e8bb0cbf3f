//! Dimensions of a typical erhu. Axes: `x` across the instrument (the outer string on +x),
//! `y` up along the neck, `z` out of the python skin toward the listener; the skin lies in
//! `z = 0` centred on the origin and the bridge stands on the line `y = 0` (fig. 9).

/// Every length of the model, in metres, each a named parameter.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Dimensions {
    /// Across the skin's corners (the hexagon's circumscribed diameter): 8.8 cm.
    pub skin_width: f64,
    /// Depth of the hexagonal soundbox from the skin to its open back: 13 cm.
    pub box_depth: f64,
    /// Depth behind the skin at which the neck passes through the box's top and bottom
    /// walls; chosen so that the strings pass the paper's bowing point (fig. 9).
    pub neck_depth: f64,
    /// Length of neck below the soundbox, where the strings are anchored.
    pub neck_below_box: f64,
    /// Overall height of the instrument, bottom of the neck to its top: about 81 cm.
    pub overall_length: f64,
    /// Height of the bridge above the skin, to the top of the strings' groove.
    pub bridge_height: f64,
    /// Distance between the strings on the bridge (the bridge's top width).
    pub bridge_string_spacing: f64,
    /// Width of the bridge's foot on the skin.
    pub bridge_foot_width: f64,
    /// Vibrating length of the open strings, bridge to nut: 0.387 m gives D4 and A4 at the
    /// tensions of table 1.
    pub vibrating_length: f64,
    /// Distance between the two strings where the nut (qianjin) pulls them to the neck.
    pub nut_string_spacing: f64,
    /// Height of the tuning pegs above the skin centre, inner (D4) and outer (A4) string.
    pub peg_heights: [f64; 2],
    /// Length of each tuning peg, from the neck's centre line backward.
    pub peg_length: f64,
    /// Half-thickness of the neck along z (its semi-major axis, table 1): the strings lie on
    /// the neck's front face at the nut.
    pub neck_front_offset: f64,
    /// Where the left hand holds (clamps) the neck, as a distance below the nut.
    pub hand_below_nut: f64,
    /// Half-width, in z about the neck, of the bottom wall band resting on the thigh.
    pub thigh_half_width: f64,
    /// Height of the paper's bowing point above the bridge line (fig. 9: y = 0.04740 m).
    pub bowing_height: f64,
    /// The paper's receiving point on the skin (fig. 9: x = 0.02356 m, y = -0.00844 m).
    pub receiving_point: [f64; 2],
}

impl Default for Dimensions {
    fn default() -> Self {
        Self {
            skin_width: 0.088,
            box_depth: 0.130,
            neck_depth: 0.0595,
            neck_below_box: 0.020,
            overall_length: 0.81,
            bridge_height: 0.010,
            bridge_string_spacing: 7.333e-3,
            bridge_foot_width: 14.667e-3,
            vibrating_length: 0.387,
            nut_string_spacing: 4.9e-3,
            peg_heights: [0.655, 0.705],
            peg_length: 0.095,
            neck_front_offset: 10.5e-3,
            hand_below_nut: 0.030,
            thigh_half_width: 0.02,
            bowing_height: 0.04740,
            receiving_point: [0.02356, -0.00844],
        }
    }
}

impl Dimensions {
    /// Circumradius of the hexagon.
    pub fn hex_radius(&self) -> f64 {
        0.5 * self.skin_width
    }

    /// Vertex `k` of the hexagon (at 60° k from +x, flats at top and bottom) at depth `z`.
    pub fn hex_vertex(&self, k: usize, z: f64) -> nalgebra::Vector3<f64> {
        let a = std::f64::consts::FRAC_PI_3 * k as f64;
        nalgebra::Vector3::new(self.hex_radius() * a.cos(), self.hex_radius() * a.sin(), z)
    }

    /// Whether `p` lies within the soundbox: inside the hexagonal tube between the skin and
    /// the open back, or within `margin` of its skin and walls.
    pub fn in_soundbox(&self, p: [f64; 3], margin: f64) -> bool {
        let [x, y, z] = p;
        if z > margin || z < -self.box_depth - margin {
            return false;
        }
        // The hexagon (flats at top and bottom) as six half-planes at the apothem.
        (0..6).all(|k| {
            let a = std::f64::consts::FRAC_PI_3 * k as f64 + std::f64::consts::FRAC_PI_6;
            x * a.cos() + y * a.sin() <= self.hex_apothem() + margin
        })
    }

    /// Distance from the skin centre to its top and bottom flats.
    pub fn hex_apothem(&self) -> f64 {
        self.hex_radius() * 3f64.sqrt() / 2.0
    }

    /// Height of the neck's lower end.
    pub fn neck_bottom(&self) -> f64 {
        -self.hex_apothem() - self.neck_below_box
    }

    /// Height of the neck's upper end.
    pub fn neck_top(&self) -> f64 {
        self.neck_bottom() + self.overall_length
    }

    /// Checks that the dimensions describe a buildable instrument.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("skin_width", self.skin_width),
            ("box_depth", self.box_depth),
            ("neck_depth", self.neck_depth),
            ("neck_below_box", self.neck_below_box),
            ("overall_length", self.overall_length),
            ("bridge_height", self.bridge_height),
            ("bridge_string_spacing", self.bridge_string_spacing),
            ("bridge_foot_width", self.bridge_foot_width),
            ("vibrating_length", self.vibrating_length),
            ("nut_string_spacing", self.nut_string_spacing),
            ("peg_length", self.peg_length),
            ("neck_front_offset", self.neck_front_offset),
            ("hand_below_nut", self.hand_below_nut),
            ("bowing_height", self.bowing_height),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "dimension {name} must be a positive length, got {v}"
                ));
            }
        }
        if self.bridge_foot_width >= self.skin_width {
            return Err("the bridge's foot must fit on the skin".into());
        }
        if self.neck_depth >= self.box_depth {
            return Err("the neck must pass through the box: neck_depth < box_depth".into());
        }
        if self.vibrating_length + self.hex_apothem() > self.neck_top() {
            return Err("the nut would lie above the top of the neck".into());
        }
        for h in self.peg_heights {
            if h <= self.vibrating_length || h >= self.neck_top() {
                return Err(format!(
                    "peg height {h} must lie between the nut and the neck top"
                ));
            }
        }
        if self.bowing_height >= self.vibrating_length {
            return Err("the bowing point must lie between bridge and nut".into());
        }
        Ok(())
    }
}
