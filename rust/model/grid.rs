//! The grid: element lengths per section, graded refinement near section
//! changes and stabilizers, and the per-element and per-node properties of
//! model.md §2.

use super::hole::{HolePath, SurveyStation};
use crate::error::{check, Error};
use crate::settings::{record, settings, Bounds, Record, Table};
use std::f64::consts::PI;

settings! {
    /// The hole (`[hole]`): its diameter wherever no `well.hole` interval applies.
    #[derive(Debug, Clone, PartialEq)]
    pub struct Hole in "hole" {
        /// Diameter of the hole (the bit's gauge).
        diameter: f64 = 0.2413, "m", Bounds::Above(0.0);
    }
}

settings! {
    /// How the grid refines (`[numerics]`).
    #[derive(Debug, Clone, PartialEq)]
    pub struct GridRefinement in "numerics" {
        /// Largest element across a stabilizer (model.md §2).
        stabilizer_element_length: f64 = 0.5, "m", Bounds::AboveUpTo(0.0, 0.5);
        /// Largest ratio of adjacent element lengths.
        grading: f64 = 2.0, "", Bounds::Between(1.0, 10.0);
    }
}

record! {
    /// One section of the string (top to bottom): `[[sections]]` of a case file.
    #[derive(Debug, Clone, PartialEq)]
    pub struct SectionSpec in "sections" {
        /// Length along the string (the string's length is the sum).
        length: f64 = None, "m", Bounds::Above(0.0);
        /// Outer diameter (at most the hole's; equal to it for a full-gauge bit).
        od: f64 = None, "m", Bounds::Above(0.0);
        /// Inner diameter (below od; 0 for a solid part, the bit).
        id: f64 = None, "m", Bounds::AtLeast(0.0);
        /// Mass eccentricity as a fraction of the outer radius, e / r_o (Table 1: 0.003 for drill pipe, 0.013 for the BHA).
        eccentricity_ratio: f64 = None, "", Bounds::AtLeastBelow(0.0, 1.0);
        /// Target element length of the grid in the section.
        element_length: f64 = Some(5.0), "m", Bounds::Above(0.0);
    }
}

record! {
    /// A stabilizer: blades of a larger diameter over part of a section,
    /// `[[stabilizers]]` of a case file. Its stiffness and mass are the
    /// section's: only the contact radius changes (model.md §2).
    #[derive(Debug, Clone, PartialEq)]
    pub struct StabilizerSpec in "stabilizers" {
        /// Distance of the blades' centre above the bit end of the string (the blades inside one section, stabilizers not overlapping).
        distance_from_bit: f64 = None, "m", Bounds::AtLeast(0.0);
        /// Blade length.
        length: f64 = None, "m", Bounds::Above(0.0);
        /// Blade outer diameter: larger than the section it sits on, smaller than the hole by at least 2 × contact.min_clearance.
        od: f64 = None, "m", Bounds::Above(0.0);
    }
}

record! {
    /// A stretch of hole of its own diameter (a casing, a washout, an
    /// under-reamed section) between measured depths along the undeformed
    /// string from the surface: `[well] hole` rows of a case file.
    #[derive(Debug, Clone, PartialEq)]
    pub struct HoleInterval in "hole" {
        /// Measured depth of the interval's top.
        top: f64 = None, "m", Bounds::AtLeast(0.0);
        /// Measured depth of its bottom (below the top).
        bottom: f64 = None, "m", Bounds::Above(0.0);
        /// Hole diameter over the interval.
        diameter: f64 = None, "m", Bounds::Above(0.0);
    }
}

/// What the grid is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct GridSpec {
    pub sections: Vec<SectionSpec>,
    pub stabilizers: Vec<StabilizerSpec>,
    /// Largest element across a stabilizer and grading of element lengths.
    pub refinement: GridRefinement,
    /// Borehole diameter wherever no interval of `hole_intervals` applies.
    pub hole: Hole,
    /// Stretches of other diameter (non-overlapping).
    pub hole_intervals: Vec<HoleInterval>,
    /// Directional survey of the hole axis; empty (or every station at
    /// inclination 0) for the vertical hole.
    pub survey: Vec<SurveyStation>,
}

/// Grid and geometric properties. Element j lies between nodes j and j+1.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Node arc lengths from the surface, m (N+1).
    pub s_nodes: Vec<f64>,
    /// Element lengths Δs_j, m (N).
    pub ds: Vec<f64>,
    /// Section index of each element.
    pub elem_section: Vec<usize>,
    /// Element outer and inner radius of the pipe body, m (σ_b, stiffness, mass).
    pub elem_r_out: Vec<f64>,
    pub elem_r_in: Vec<f64>,
    /// Element contact radius, m: the stabilizer's where one covers the element.
    pub elem_r_contact: Vec<f64>,
    /// Cross-section area S, m², and second moment I, m⁴ (polar I_z = 2I).
    pub elem_area: Vec<f64>,
    pub elem_inertia: Vec<f64>,
    /// Element mass eccentricity e, m.
    pub elem_ecc: Vec<f64>,
    /// Node control length ℓ_i (half of each adjacent element), m.
    pub node_ctrl_len: Vec<f64>,
    /// Node contact radius r_o (larger of the adjacent elements'), m.
    pub node_r_contact: Vec<f64>,
    /// Node clearance r_c = r_w − r_o, m.
    pub node_clearance: Vec<f64>,
    /// Borehole radius r_w at the node, m: the smaller of its two elements'.
    pub node_hole_radius: Vec<f64>,
    /// The hole axis of a deviated well; None for the vertical hole (the
    /// −Z axis, handled without a path so that its results stay exact).
    pub hole: Option<HolePath>,
}

impl Grid {
    pub fn n_elements(&self) -> usize {
        self.ds.len()
    }
    pub fn n_nodes(&self) -> usize {
        self.s_nodes.len()
    }
    /// Total length L, m.
    pub fn length(&self) -> f64 {
        *self.s_nodes.last().unwrap()
    }
    /// Arc length of element centres, m.
    pub fn s_elements(&self) -> Vec<f64> {
        self.s_nodes.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
    }
    /// Length-weighted mean of an element quantity at node i (model.md §2).
    pub fn node_mean(&self, elem: &[f64], i: usize) -> f64 {
        let n = self.n_elements();
        let (mut sum, mut w) = (0.0, 0.0);
        if i > 0 {
            sum += elem[i - 1] * self.ds[i - 1];
            w += self.ds[i - 1];
        }
        if i < n {
            sum += elem[i] * self.ds[i];
            w += self.ds[i];
        }
        sum / w
    }

    /// Builds the grid. Errors name the offending field.
    pub fn build(spec: &GridSpec) -> Result<Grid, Error> {
        validate(spec)?;
        let hole_radius_at = |s: f64| -> f64 {
            let inside = spec.hole_intervals.iter().find(|h| s > h.top && s < h.bottom);
            0.5 * inside.map_or(spec.hole.diameter, |h| h.diameter)
        };
        let length: f64 = spec.sections.iter().map(|s| s.length).sum();

        // Section boundaries, from the surface.
        let mut sec_top = Vec::with_capacity(spec.sections.len() + 1);
        let mut acc = 0.0;
        sec_top.push(0.0);
        for s in &spec.sections {
            acc += s.length;
            sec_top.push(acc);
        }
        *sec_top.last_mut().unwrap() = length;
        let stab_span: Vec<(f64, f64)> = spec
            .stabilizers
            .iter()
            .map(|st| {
                let c = length - st.distance_from_bit;
                ((c - 0.5 * st.length).max(0.0), (c + 0.5 * st.length).min(length))
            })
            .collect();

        let section_at = |s: f64| -> usize {
            let k = sec_top.partition_point(|&top| top <= s);
            k.saturating_sub(1).min(spec.sections.len() - 1)
        };
        // Breakpoints: every section boundary and stabilizer edge becomes a
        // node. A stabilizer edge closer to another breakpoint than a quarter
        // of the local element length is snapped onto it (shifting the edge by
        // less than that), so no sliver element is made. Section boundaries
        // are never moved.
        let local_h = |s: f64| {
            let k = section_at(s.min(length - 1e-12));
            spec.sections[k].element_length.min(spec.refinement.stabilizer_element_length)
        };
        let mut breaks: Vec<f64> = sec_top.clone();
        // Stabilizer edges and the ends of hole intervals inside the string.
        let mut edges: Vec<f64> = stab_span.iter().flat_map(|&(a, b)| [a, b]).collect();
        edges.extend(spec.hole_intervals.iter().flat_map(|h| [h.top, h.bottom]).filter(|&e| e > 0.0 && e < length));
        edges.sort_by(|a, b| a.total_cmp(b));
        for e in edges {
            let near = breaks.iter().any(|&b| (b - e).abs() < 0.25 * local_h(e).min(local_h(b)));
            if !near {
                breaks.push(e);
            }
        }
        breaks.sort_by(|a, b| a.total_cmp(b));

        let stab_at = |s: f64| -> Option<usize> { stab_span.iter().position(|&(a, b)| s > a && s < b) };

        // Target element length of each interval between breakpoints.
        let intervals: Vec<(f64, f64, f64)> = breaks
            .windows(2)
            .map(|w| {
                let mid = 0.5 * (w[0] + w[1]);
                let mut h = spec.sections[section_at(mid)].element_length;
                if stab_at(mid).is_some() {
                    h = h.min(spec.refinement.stabilizer_element_length);
                }
                (w[0], w[1], h)
            })
            .collect();

        // Graded size field: from every interval, sizes may grow linearly with
        // distance. Equidistributing ∫ds/h over h = a + k·s makes successive
        // elements grow by e^k, so slope k = ln(grading) keeps adjacent
        // elements within the grading ratio.
        let slope = spec.refinement.grading.ln();
        let size = |s: f64| -> f64 {
            intervals
                .iter()
                .map(|&(a, b, h)| {
                    let dist = if s < a {
                        a - s
                    } else if s > b {
                        s - b
                    } else {
                        0.0
                    };
                    h + slope * dist
                })
                .fold(f64::INFINITY, f64::min)
        };

        let mut s_nodes = vec![0.0];
        for &(a, b, _) in &intervals {
            // Equidistribute ∫ ds / h(s) over the interval.
            let m = 256usize.max((8.0 * (b - a) / size(0.5 * (a + b))).ceil() as usize);
            let mut cum = Vec::with_capacity(m + 1);
            cum.push(0.0);
            let dx = (b - a) / m as f64;
            for k in 0..m {
                let x = a + (k as f64 + 0.5) * dx;
                cum.push(cum[k] + dx / size(x));
            }
            let total = cum[m];
            // Elements: the smallest count whose size fits, with 10⁻⁷ of the
            // count as slack, so that a length's last digits (6800.0000012 m
            // for 22 309.71129 ft) do not add an element.
            let n = ((total - 1e-7 * total.max(1.0)).ceil() as usize).max(1);
            let mut k = 0;
            for e in 1..n {
                let target = total * e as f64 / n as f64;
                while cum[k + 1] < target {
                    k += 1;
                }
                let frac = (target - cum[k]) / (cum[k + 1] - cum[k]);
                s_nodes.push(a + (k as f64 + frac) * dx);
            }
            s_nodes.push(b);
        }

        let n = s_nodes.len() - 1;
        let ds: Vec<f64> = s_nodes.windows(2).map(|w| w[1] - w[0]).collect();
        let mut g = Grid {
            s_nodes,
            ds,
            elem_section: Vec::with_capacity(n),
            elem_r_out: Vec::with_capacity(n),
            elem_r_in: Vec::with_capacity(n),
            elem_r_contact: Vec::with_capacity(n),
            elem_area: Vec::with_capacity(n),
            elem_inertia: Vec::with_capacity(n),
            elem_ecc: Vec::with_capacity(n),
            node_ctrl_len: Vec::new(),
            node_r_contact: Vec::new(),
            node_clearance: Vec::new(),
            node_hole_radius: Vec::new(),
            hole: None,
        };
        let mut elem_hole = Vec::with_capacity(n);
        for j in 0..n {
            let mid = 0.5 * (g.s_nodes[j] + g.s_nodes[j + 1]);
            let k = section_at(mid);
            let sec = &spec.sections[k];
            let (ro, ri) = (0.5 * sec.od, 0.5 * sec.id);
            g.elem_section.push(k);
            g.elem_r_out.push(ro);
            g.elem_r_in.push(ri);
            // A stabilizer never makes the part thinner than its body.
            g.elem_r_contact.push(match stab_at(mid) {
                Some(st) => ro.max(0.5 * spec.stabilizers[st].od),
                None => ro,
            });
            g.elem_area.push(PI * (ro * ro - ri * ri));
            g.elem_inertia.push(0.25 * PI * (ro.powi(4) - ri.powi(4)));
            g.elem_ecc.push(sec.eccentricity_ratio * ro);
            let rw = hole_radius_at(mid);
            let rc = *g.elem_r_contact.last().unwrap();
            if rc > rw {
                let what = match spec.hole_intervals.iter().position(|h| mid > h.top && mid < h.bottom) {
                    Some(h) => format!("hole[{h}].diameter"),
                    None => "hole.diameter".to_string(),
                };
                return Err(Error::invalid(
                    what,
                    2.0 * rw,
                    format!(
                        "is smaller than the string there (contact diameter {} m at {mid:.3} m from the top)",
                        2.0 * rc
                    ),
                ));
            }
            elem_hole.push(rw);
        }
        for i in 0..=n {
            let left = if i > 0 { g.ds[i - 1] } else { 0.0 };
            let right = if i < n { g.ds[i] } else { 0.0 };
            g.node_ctrl_len.push(0.5 * (left + right));
            let rl = if i > 0 { g.elem_r_contact[i - 1] } else { 0.0 };
            let rr = if i < n { g.elem_r_contact[i] } else { 0.0 };
            let r = rl.max(rr);
            let wl = if i > 0 { elem_hole[i - 1] } else { f64::INFINITY };
            let wr = if i < n { elem_hole[i] } else { f64::INFINITY };
            let rw = wl.min(wr);
            g.node_r_contact.push(r);
            g.node_hole_radius.push(rw);
            g.node_clearance.push(rw - r);
        }
        if !HolePath::is_vertical(&spec.survey) {
            let path = HolePath::new(&spec.survey)?;
            let length = g.length();
            check(
                "survey",
                path.total_depth(),
                path.total_depth() >= length - 1e-6,
                &format!("must reach the bit: its last station (MD, m) lies above the string's {length} m"),
            )?;
            g.hole = Some(path);
        }
        Ok(g)
    }

    /// Index of the node nearest to `distance_from_bit` m above the bit.
    pub fn node_above_bit(&self, distance_from_bit: f64) -> usize {
        let s = self.length() - distance_from_bit;
        let k = self.s_nodes.partition_point(|&x| x < s);
        if k == 0 {
            0
        } else if k >= self.s_nodes.len() {
            self.s_nodes.len() - 1
        } else if (self.s_nodes[k] - s) < (s - self.s_nodes[k - 1]) {
            k
        } else {
            k - 1
        }
    }
}

/// Largest grid the builder accepts (≈ 1.5 GB of integrator buffers).
const MAX_ELEMENTS: f64 = 1e6;

fn validate(spec: &GridSpec) -> Result<(), Error> {
    if spec.sections.is_empty() {
        return Err(Error::invalid("sections", "[]", "at least one section is needed"));
    }
    if let Some(e) = spec.hole.problems().into_iter().chain(spec.refinement.problems()).next() {
        return Err(e);
    }
    // Each field against its declared bounds, then the rules between fields.
    let own = spec.sections.iter().enumerate().flat_map(|(k, s)| s.problems_at(k));
    let own = own.chain(spec.stabilizers.iter().enumerate().flat_map(|(k, s)| s.problems_at(k)));
    let own = own.chain(spec.hole_intervals.iter().enumerate().flat_map(|(k, h)| h.problems_at(k)));
    if let Some(e) = own.into_iter().next() {
        return Err(e);
    }
    for (k, s) in spec.sections.iter().enumerate() {
        check(&format!("sections[{k}].id"), s.id, s.id < s.od, &format!("must be smaller than od = {} m", s.od))?;
    }
    let length: f64 = spec.sections.iter().map(|s| s.length).sum();
    let mut previous_bottom = f64::NEG_INFINITY;
    for (k, h) in spec.hole_intervals.iter().enumerate() {
        let f = |name: &str| format!("hole[{k}].{name}");
        check(&f("bottom"), h.bottom, h.bottom > h.top, &format!("must exceed top = {} m", h.top))?;
        check(
            &f("top"),
            h.top,
            h.top >= previous_bottom,
            &format!("must not lie above the previous interval's bottom {previous_bottom} m (intervals in order, not overlapping)"),
        )?;
        previous_bottom = h.bottom;
    }
    let elements: f64 = spec.sections.iter().map(|s| s.length / s.element_length).sum();
    if elements > MAX_ELEMENTS {
        let k = (0..spec.sections.len())
            .max_by(|&a, &b| {
                let n = |i: usize| spec.sections[i].length / spec.sections[i].element_length;
                n(a).total_cmp(&n(b))
            })
            .unwrap();
        return Err(Error::invalid(
            format!("sections[{k}].element_length"),
            spec.sections[k].element_length,
            format!("would make a grid of {elements:.3e} elements, more than {MAX_ELEMENTS:.0e}"),
        ));
    }
    for (k, st) in spec.stabilizers.iter().enumerate() {
        let f = |name: &str| format!("stabilizers[{k}].{name}");
        check(
            &f("distance_from_bit"),
            st.distance_from_bit,
            st.distance_from_bit - 0.5 * st.length >= 0.0 && st.distance_from_bit + 0.5 * st.length <= length,
            &format!("puts the stabilizer (length {} m) outside the string of length {length} m", st.length),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::table2_spec as table2;

    /// The grid covers the string exactly, puts nodes on every section change,
    /// keeps adjacent elements within the grading ratio (plus the rounding of
    /// equidistribution, hence the 10 % margin) and never exceeds the targets.
    #[test]
    fn table2_grid_is_graded_and_exact() {
        let g = Grid::build(&table2(None)).unwrap();
        assert!((g.length() - 10000.25).abs() < 1e-9);
        for b in [6800.0, 9780.0, 10000.0] {
            assert!(g.s_nodes.iter().any(|&s| (s - b).abs() < 1e-9), "no node at {b}");
        }
        for w in g.ds.windows(2) {
            let r = w[0].max(w[1]) / w[0].min(w[1]);
            assert!(r <= 2.0 * 1.1, "adjacent ratio {r}");
        }
        assert!(g.ds.iter().all(|&h| h <= 5.0 + 1e-9));
        // ≈ 1360 + 596 + 220 + 1 elements plus the graded transitions.
        assert!(g.n_elements() > 2177 && g.n_elements() < 2240, "{}", g.n_elements());
    }

    /// A stabilizer's elements are ≤ 0.5 m, take its OD as contact radius and
    /// keep the collar's body radius (model.md §2).
    #[test]
    fn stabilizer_elements_take_its_contact_radius() {
        let st = StabilizerSpec { distance_from_bit: 15.0, length: 1.0, od: 0.239 };
        let g = Grid::build(&table2(Some(st))).unwrap();
        let c = g.length() - 15.0;
        let mut covered = 0;
        for j in 0..g.n_elements() {
            let mid = 0.5 * (g.s_nodes[j] + g.s_nodes[j + 1]);
            if (mid - c).abs() < 0.5 {
                covered += 1;
                assert!(g.ds[j] <= 0.5 + 1e-12);
                assert_eq!(g.elem_r_contact[j], 0.1195);
                assert_eq!(g.elem_r_out[j], 0.0889);
            }
        }
        assert!(covered >= 2);
        let i = g.node_above_bit(15.0);
        assert!((g.node_clearance[i] - (0.12065 - 0.1195)).abs() < 1e-12);
    }

    /// A stabilizer whose edge nearly coincides with another breakpoint is
    /// snapped onto it instead of leaving a sliver element (which would set
    /// the explicit time step): elements stay ≥ 1/4 of the local target and
    /// the grading holds (with a 10 % allowance for equidistribution).
    #[test]
    fn no_sliver_elements_near_coincident_edges() {
        for centre in [0.76, 0.7501, 0.62501] {
            let st = StabilizerSpec { distance_from_bit: centre, length: 1.0, od: 0.239 };
            let g = Grid::build(&table2(Some(st))).unwrap();
            let smallest = g.ds.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(smallest >= 0.25 * 0.25 - 1e-12, "centre {centre}: element {smallest}");
            for w in g.ds.windows(2) {
                assert!(w[0].max(w[1]) / w[0].min(w[1]) <= 2.0 * 1.1 * 1.25, "centre {centre}");
            }
        }
    }

    /// A hole interval (a casing above the open hole, here 0.3 m to 9000 m)
    /// gives its nodes its own clearance, puts nodes on its ends, and takes
    /// the smaller hole at the node on its end; a hole narrower than the
    /// string, or intervals out of order, are errors naming the interval.
    #[test]
    fn hole_intervals_set_the_local_clearance() {
        let mut spec = table2(None);
        spec.hole_intervals = vec![HoleInterval { top: 0.0, bottom: 9000.0, diameter: 0.3 }];
        let g = Grid::build(&spec).unwrap();
        assert!(g.s_nodes.iter().any(|&s| (s - 9000.0).abs() < 1e-9), "no node at the interval's end");
        for (i, &s) in g.s_nodes.iter().enumerate() {
            let r = g.node_r_contact[i];
            let expect = if s < 9000.0 - 1e-9 { 0.15 } else { 0.12065 };
            assert!((g.node_clearance[i] - (expect - r)).abs() < 1e-12, "node {i} at {s}");
            assert_eq!(g.node_hole_radius[i], expect);
        }
        spec.hole_intervals = vec![HoleInterval { top: 9900.0, bottom: 9990.0, diameter: 0.15 }];
        let e = Grid::build(&spec).unwrap_err().to_string();
        assert!(e.contains("hole[0].diameter") && e.contains("smaller than the string"), "{e}");
        spec.hole_intervals = vec![
            HoleInterval { top: 0.0, bottom: 500.0, diameter: 0.3 },
            HoleInterval { top: 400.0, bottom: 900.0, diameter: 0.3 },
        ];
        let e = Grid::build(&spec).unwrap_err().to_string();
        assert!(e.contains("hole[1].top"), "{e}");
    }

    /// Bad input is an error naming the field, never a panic.
    #[test]
    fn bad_input_names_the_field() {
        let mut s = table2(None);
        s.sections[2].id = 0.19;
        let e = Grid::build(&s).unwrap_err().to_string();
        assert!(e.contains("sections[2].id") && e.contains("0.19"), "{e}");
        let s = table2(Some(StabilizerSpec { distance_from_bit: 20000.0, length: 1.0, od: 0.2 }));
        let e = Grid::build(&s).unwrap_err().to_string();
        assert!(e.contains("stabilizers[0].distance_from_bit"), "{e}");
        let mut s = table2(None);
        s.sections[0].length = f64::NAN;
        assert!(Grid::build(&s).unwrap_err().to_string().contains("finite"));
        let mut s = table2(None);
        s.sections[0].element_length = 1e-6;
        assert!(Grid::build(&s).unwrap_err().to_string().contains("sections[0].element_length"));
    }
}
