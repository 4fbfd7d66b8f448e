//! Vocal-tract area functions and the smooth 2D channel widths built from them.
//!
//! An area function is a list of tube sections from the glottis to the lips, each
//! with a length and a cross-sectional area. Story (2008, JASA 123:327, male
//! speaker) /i/, /a/, /u/ ship with the crate; any other table is read from a text
//! file ([`AreaFunction::from_file`]). A 2D channel replaces the area by a width,
//! `w = w_max (A / A_max)^gamma`: `gamma = 1` keeps the plane-wave (1D) resonances
//! (Arnela & Guasch 2014, JASA 135:369), smaller `gamma` narrows the spread of
//! widths. `w_max = d_max (pi/2) / 1.84`, `d_max = 2 sqrt(A_max / pi)`, puts the
//! channel's first cross mode where the tube's is (the default).
//!
//! Walls are smooth: [`WidthProfile`] interpolates the section widths at the
//! section centres by a monotone piecewise-cubic Hermite (Fritsch–Carlson) curve,
//! which is C1, overshoots nowhere (a constriction stays the narrowest point) and
//! keeps the ends at the first and last section widths.

use crate::error::{PhonationError, Result};

/// Story (2008) areas in cm^2, glottis to lips, 44 sections each; section lengths in cm.
const STORY_I: (f64, [f64; 44]) = (
    0.384,
    [
        0.51, 0.59, 0.62, 0.72, 1.24, 2.30, 3.30, 3.59, 3.22, 2.86, 3.00, 3.61, 4.39, 4.95, 5.17,
        5.16, 5.18, 5.26, 5.20, 5.02, 4.71, 4.13, 3.43, 2.83, 2.32, 1.83, 1.46, 1.23, 1.08, 0.94,
        0.80, 0.67, 0.55, 0.46, 0.40, 0.36, 0.35, 0.35, 0.38, 0.51, 0.74, 0.92, 0.96, 0.91,
    ],
);
const STORY_A: (f64, [f64; 44]) = (
    0.388,
    [
        0.56, 0.62, 0.66, 0.78, 0.97, 1.16, 1.12, 0.82, 0.55, 0.45, 0.37, 0.29, 0.21, 0.15, 0.16,
        0.25, 0.34, 0.43, 0.54, 0.61, 0.67, 0.98, 1.76, 2.75, 3.52, 4.08, 4.74, 5.61, 6.60, 7.61,
        8.48, 9.06, 9.29, 9.26, 9.06, 8.64, 7.91, 6.98, 6.02, 5.13, 4.55, 4.52, 4.71, 4.72,
    ],
);
const STORY_U: (f64, [f64; 44]) = (
    0.445,
    [
        0.54, 0.61, 0.66, 0.75, 1.13, 1.99, 2.83, 2.90, 2.52, 2.40, 2.83, 3.56, 3.99, 3.89, 3.50,
        3.04, 2.64, 2.44, 2.31, 2.07, 1.80, 1.52, 1.14, 0.74, 0.42, 0.22, 0.14, 0.20, 0.47, 0.89,
        1.15, 1.42, 2.17, 3.04, 3.69, 4.70, 5.74, 5.41, 3.82, 2.34, 1.35, 0.65, 0.29, 0.16,
    ],
);

/// Names of the shipped area functions.
pub const SHIPPED: [&str; 3] = ["story2008_i", "story2008_a", "story2008_u"];

/// Tube sections from the glottis to the lips (SI: m, m^2).
#[derive(Debug, Clone, PartialEq)]
pub struct AreaFunction {
    /// Where the table comes from.
    pub source: String,
    /// Length of each section, m.
    pub lengths_m: Vec<f64>,
    /// Area of each section, m^2.
    pub areas_m2: Vec<f64>,
}

impl AreaFunction {
    /// A shipped table by name (`story2008_i`, `story2008_a`, `story2008_u`).
    pub fn shipped(name: &str) -> Result<Self> {
        let (dl, a) = match name {
            "story2008_i" => STORY_I,
            "story2008_a" => STORY_A,
            "story2008_u" => STORY_U,
            other => {
                return Err(PhonationError::field(
                    "geometry.tract.area_function",
                    "unknown shipped area function",
                    format!("'{other}'"),
                    format!("{} or a file path ending in .txt/.csv", SHIPPED.join(", ")),
                ))
            }
        };
        Ok(AreaFunction {
            source: format!(
                "Story (2008), JASA 123:327, vowel /{}/, male speaker",
                &name[10..]
            ),
            lengths_m: vec![dl * 1e-2; a.len()],
            areas_m2: a.iter().map(|v| v * 1e-4).collect(),
        })
    }

    /// A uniform tube of `length_m` and `area_m2` in `n` sections.
    pub fn uniform(length_m: f64, area_m2: f64, n: usize) -> Self {
        AreaFunction {
            source: "uniform tube".into(),
            lengths_m: vec![length_m / n as f64; n],
            areas_m2: vec![area_m2; n],
        }
    }

    /// Reads a table: one section a line, `length_cm area_cm2` separated by spaces,
    /// tabs or a comma; `#` starts a comment; blank lines are skipped.
    pub fn from_file(path: &str) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| PhonationError::Io {
            path: path.into(),
            message: e.to_string(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses the text of a table (see [`AreaFunction::from_file`]).
    pub fn parse(text: &str, origin: &str) -> Result<Self> {
        let mut lengths_m = Vec::new();
        let mut areas_m2 = Vec::new();
        for (ln, line) in text.lines().enumerate() {
            let body = line.split('#').next().unwrap_or("").trim();
            if body.is_empty() {
                continue;
            }
            let cols: Vec<&str> = body
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .collect();
            let field = format!("{origin}: line {}", ln + 1);
            if cols.len() != 2 {
                return Err(PhonationError::field(
                    field,
                    "expected two numbers",
                    format!("'{body}'"),
                    "section length in cm and area in cm^2",
                ));
            }
            let num = |s: &str, what: &str| -> Result<f64> {
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
                    _ => Err(PhonationError::field(
                        field.clone(),
                        format!("{what} is not a positive number"),
                        format!("'{s}'"),
                        "a finite number > 0",
                    )),
                }
            };
            lengths_m.push(num(cols[0], "section length (cm)")? * 1e-2);
            areas_m2.push(num(cols[1], "area (cm^2)")? * 1e-4);
        }
        if lengths_m.len() < 2 {
            return Err(PhonationError::field(
                origin,
                "an area function needs at least two sections",
                lengths_m.len(),
                ">= 2 lines of 'length_cm area_cm2'",
            ));
        }
        Ok(AreaFunction {
            source: format!("file {origin}"),
            lengths_m,
            areas_m2,
        })
    }

    /// Total length, m.
    pub fn length(&self) -> f64 {
        self.lengths_m.iter().sum()
    }

    /// Largest area, m^2.
    pub fn max_area(&self) -> f64 {
        self.areas_m2.iter().cloned().fold(0.0, f64::max)
    }

    /// The same shape stretched to `length_m`.
    pub fn scaled_to(&self, length_m: f64) -> Self {
        let s = length_m / self.length();
        AreaFunction {
            source: self.source.clone(),
            lengths_m: self.lengths_m.iter().map(|l| l * s).collect(),
            areas_m2: self.areas_m2.clone(),
        }
    }

    /// `w_max` of the cross-mode-matching rule: `d_max (pi/2) / 1.84`, m.
    pub fn default_max_width(&self) -> f64 {
        let d_max = 2.0 * (self.max_area() / std::f64::consts::PI).sqrt();
        d_max * std::f64::consts::FRAC_PI_2 / 1.84
    }

    /// Section widths `w_max (A / A_max)^gamma`, m.
    pub fn widths(&self, max_width_m: f64, gamma: f64) -> Vec<f64> {
        let a_max = self.max_area();
        self.areas_m2
            .iter()
            .map(|a| max_width_m * (a / a_max).powf(gamma))
            .collect()
    }
}

/// A smooth width `w(y)` of a straight channel, `y` from 0 (glottis) to `length`.
#[derive(Debug, Clone, PartialEq)]
pub struct WidthProfile {
    /// Knots (m) and widths there (m), with Hermite slopes.
    y: Vec<f64>,
    w: Vec<f64>,
    slope: Vec<f64>,
}

impl WidthProfile {
    /// Monotone cubic through the section widths at the section centres, with the end
    /// widths held to the ends.
    pub fn from_sections(lengths_m: &[f64], widths_m: &[f64]) -> Self {
        let mut y = vec![0.0];
        let mut w = vec![widths_m[0]];
        let mut acc = 0.0;
        for (l, wi) in lengths_m.iter().zip(widths_m) {
            y.push(acc + 0.5 * l);
            w.push(*wi);
            acc += l;
        }
        y.push(acc);
        w.push(*widths_m.last().unwrap_or(&0.0));
        Self::pchip(y, w)
    }

    /// A constant width.
    pub fn uniform(length_m: f64, width_m: f64) -> Self {
        Self::pchip(vec![0.0, length_m], vec![width_m, width_m])
    }

    /// Fritsch–Carlson monotone Hermite slopes.
    fn pchip(y: Vec<f64>, w: Vec<f64>) -> Self {
        let n = y.len();
        let h: Vec<f64> = (0..n - 1).map(|i| y[i + 1] - y[i]).collect();
        let d: Vec<f64> = (0..n - 1).map(|i| (w[i + 1] - w[i]) / h[i]).collect();
        let mut m = vec![0.0; n];
        for i in 1..n - 1 {
            if d[i - 1] * d[i] > 0.0 {
                let (w1, w2) = (2.0 * h[i] + h[i - 1], h[i] + 2.0 * h[i - 1]);
                m[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i]);
            }
        }
        // Flat ends: the first and last half sections keep their width.
        WidthProfile { y, w, slope: m }
    }

    /// Channel length, m.
    pub fn length(&self) -> f64 {
        *self.y.last().unwrap_or(&0.0)
    }

    /// Width at `y` (clamped to the channel), m.
    pub fn width(&self, y: f64) -> f64 {
        let n = self.y.len();
        let y = y.clamp(self.y[0], self.y[n - 1]);
        let i = match self.y.partition_point(|&v| v <= y) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        };
        let h = self.y[i + 1] - self.y[i];
        let t = (y - self.y[i]) / h;
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.w[i]
            + (t3 - 2.0 * t2 + t) * h * self.slope[i]
            + (-2.0 * t3 + 3.0 * t2) * self.w[i + 1]
            + (t3 - t2) * h * self.slope[i + 1]
    }

    /// `n` equal sections sampling the width at their centres (for 1D computations).
    pub fn sampled(&self, n: usize) -> (Vec<f64>, Vec<f64>) {
        let dl = self.length() / n as f64;
        let l = vec![dl; n];
        let w = (0..n).map(|i| self.width((i as f64 + 0.5) * dl)).collect();
        (l, w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_tables_have_44_sections_and_native_lengths() {
        let i = AreaFunction::shipped("story2008_i").unwrap();
        assert_eq!(i.areas_m2.len(), 44);
        assert!((i.length() - 44.0 * 0.384e-2).abs() < 1e-12);
        assert!((i.max_area() - 5.26e-4).abs() < 1e-12);
        // w_max for /i/ (docs/references.md R3: 22.09 mm).
        assert!((i.default_max_width() - 22.09e-3).abs() < 0.01e-3);
        assert!(AreaFunction::shipped("story2008_o").is_err());
    }

    #[test]
    fn profile_interpolates_centres_without_overshoot() {
        let a = AreaFunction::shipped("story2008_u").unwrap();
        let w = a.widths(a.default_max_width(), 1.0);
        let p = WidthProfile::from_sections(&a.lengths_m, &w);
        let mut y = 0.0;
        for (l, wi) in a.lengths_m.iter().zip(&w) {
            assert!((p.width(y + 0.5 * l) - wi).abs() < 1e-12);
            y += l;
        }
        let (lo, hi) = w
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        for k in 0..=2000 {
            let v = p.width(p.length() * k as f64 / 2000.0);
            assert!(v >= lo - 1e-15 && v <= hi + 1e-15);
        }
    }

    #[test]
    fn file_tables_parse_and_bad_lines_are_named() {
        let t = "# length_cm area_cm2\n0.5 1.0\n0.5, 2.0 # comment\n\n";
        let a = AreaFunction::parse(t, "x.txt").unwrap();
        assert_eq!(a.areas_m2, vec![1e-4, 2e-4]);
        let e = AreaFunction::parse("0.5 1\n0.5 -2\n", "x.txt").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("line 2") && msg.contains("-2"), "{msg}");
        assert!(AreaFunction::parse("0.5 1 3\n", "x.txt").is_err());
    }
}
