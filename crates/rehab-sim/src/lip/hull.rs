//! Convex polygons in the ground plane: the support of the feet on the
//! ground, the CoP saturation to it, and the DCM capture test. Metres.

use rehab_core::polygon::SupportPolygon;

/// A convex polygon, vertices counter-clockwise.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexPolygon {
    vertices: Vec<[f64; 2]>,
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

impl ConvexPolygon {
    /// The convex hull of the points (Andrew's monotone chain).
    pub fn hull(points: &[[f64; 2]]) -> Self {
        let mut p: Vec<[f64; 2]> = points.to_vec();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        if p.len() < 3 {
            return Self { vertices: p };
        }
        let mut lower: Vec<[f64; 2]> = Vec::new();
        for &q in &p {
            while lower.len() >= 2
                && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0
            {
                lower.pop();
            }
            lower.push(q);
        }
        let mut upper: Vec<[f64; 2]> = Vec::new();
        for &q in p.iter().rev() {
            while upper.len() >= 2
                && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0
            {
                upper.pop();
            }
            upper.push(q);
        }
        lower.pop();
        upper.pop();
        lower.extend(upper);
        Self { vertices: lower }
    }

    /// The hull of rectangles.
    pub fn of_rectangles(rects: &[SupportPolygon]) -> Self {
        let pts: Vec<[f64; 2]> = rects
            .iter()
            .flat_map(|r| {
                [
                    [r.min[0], r.min[1]],
                    [r.max[0], r.min[1]],
                    [r.max[0], r.max[1]],
                    [r.min[0], r.max[1]],
                ]
            })
            .collect();
        Self::hull(&pts)
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    /// Signed distance to the boundary (m): negative inside.
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let (nearest, inside) = self.nearest(p);
        let d = ((p[0] - nearest[0]).powi(2) + (p[1] - nearest[1]).powi(2)).sqrt();
        if inside {
            -d
        } else {
            d
        }
    }

    /// Whether the point is inside (boundary included).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.nearest(p).1
    }

    /// The point itself if inside, else the nearest boundary point.
    pub fn project(&self, p: [f64; 2]) -> [f64; 2] {
        let (n, inside) = self.nearest(p);
        if inside {
            p
        } else {
            n
        }
    }

    /// Nearest boundary point and whether `p` is inside.
    fn nearest(&self, p: [f64; 2]) -> ([f64; 2], bool) {
        let v = &self.vertices;
        if v.is_empty() {
            return (p, false);
        }
        let mut inside = v.len() >= 3;
        let mut best = v[0];
        let mut best_d = f64::INFINITY;
        for i in 0..v.len() {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            if cross(a, b, p) < 0.0 {
                inside = false;
            }
            let ab = [b[0] - a[0], b[1] - a[1]];
            let len2 = ab[0] * ab[0] + ab[1] * ab[1];
            let s = if len2 > 0.0 {
                (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + s * ab[0], a[1] + s * ab[1]];
            let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d < best_d {
                best_d = d;
                best = q;
            }
        }
        (best, inside)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_feet_hull() {
        let a = SupportPolygon::new([0.0, 0.0], [0.3, 0.1]);
        let b = SupportPolygon::new([0.2, -0.3], [0.5, -0.2]);
        let h = ConvexPolygon::of_rectangles(&[a, b]);
        assert_eq!(h.vertices().len(), 6);
        assert!(h.contains([0.25, -0.1]));
        assert!(!h.contains([0.0, -0.3]));
        let p = h.project([0.6, -0.25]);
        assert!((p[0] - 0.5).abs() < 1e-12 && (p[1] + 0.25).abs() < 1e-12);
        assert!((h.signed_distance([0.15, 0.05]) + 0.05).abs() < 1e-12);
        assert!((h.signed_distance([0.15, 0.15]) - 0.05).abs() < 1e-12);
    }
}
