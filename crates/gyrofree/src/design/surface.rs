//! Where sensors can sit: the triangles of a mesh (polygons fanned into triangles), or the points
//! of a point set; candidate points on them, and the nearest point of the surface to any point.

use crate::Error;
use gyrofree_so3::Vec3;

/// A surface in the body frame (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Triangles (empty for a point set).
    pub(crate) triangles: Vec<[Vec3; 3]>,
    /// The points of a point set (empty for a mesh).
    pub(crate) points: Vec<Vec3>,
}

/// A place a sensor can sit: a point of the surface and the surface's frame there (unit
/// normal first; for a point set the body axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Position (m, body frame).
    pub position: Vec3,
    /// Unit normal (z of the site's frame).
    pub normal: Vec3,
    /// Two unit tangents completing a right-handed frame `[t1, t2, normal]`.
    pub tangents: [Vec3; 2],
}

fn frame(normal: Vec3) -> [Vec3; 2] {
    let helper = if normal.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let t1 = (helper - normal * normal.dot(&helper)).normalize();
    [t1, normal.cross(&t1)]
}

impl Surface {
    /// A surface of triangles (a mesh's faces, fanned) or of points (a point set), body frame,
    /// m; degenerate (zero-area) triangles are left out.
    ///
    /// # Errors
    /// [`Error::Design`] when nothing is left to place a sensor on (no point, no triangle of
    /// positive area) or a coordinate is not finite.
    pub fn new(triangles: Vec<[Vec3; 3]>, points: Vec<Vec3>) -> Result<Self, Error> {
        if triangles
            .iter()
            .flatten()
            .chain(&points)
            .any(|p| p.iter().any(|x| !x.is_finite()))
        {
            return Err(Error::Design(
                "a coordinate of the surface is not finite".into(),
            ));
        }
        let triangles: Vec<[Vec3; 3]> = triangles
            .into_iter()
            .filter(|[a, b, c]| (b - a).cross(&(c - a)).norm() > 0.0)
            .collect();
        if triangles.is_empty() && points.is_empty() {
            return Err(Error::Design(
                "the surface is empty: it has no point or triangle of positive area to place a \
                 sensor on"
                    .into(),
            ));
        }
        Ok(Self { triangles, points })
    }

    /// `count` candidate sites drawn with the seed: on a mesh uniformly by area (a point of a
    /// triangle by its barycentric coordinates, so it lies on the face), on a point set its
    /// points (all of them when there are fewer).
    pub(crate) fn candidates(&self, count: usize, rng: &mut Rng) -> Vec<Site> {
        if self.triangles.is_empty() {
            let step = self.points.len().div_ceil(count.max(1)).max(1);
            return self
                .points
                .iter()
                .step_by(step)
                .map(|&position| Site {
                    position,
                    normal: Vec3::z(),
                    tangents: [Vec3::x(), Vec3::y()],
                })
                .collect();
        }
        let mut cumulative = Vec::with_capacity(self.triangles.len());
        let mut total = 0.0;
        for [a, b, c] in &self.triangles {
            total += 0.5 * (b - a).cross(&(c - a)).norm();
            cumulative.push(total);
        }
        (0..count)
            .map(|_| {
                let u = rng.uniform() * total;
                let i = cumulative
                    .partition_point(|&c| c < u)
                    .min(self.triangles.len() - 1);
                let [a, b, c] = self.triangles[i];
                let (mut r1, mut r2) = (rng.uniform(), rng.uniform());
                if r1 + r2 > 1.0 {
                    (r1, r2) = (1.0 - r1, 1.0 - r2);
                }
                let position = a + (b - a) * r1 + (c - a) * r2;
                let normal = (b - a).cross(&(c - a)).normalize();
                Site {
                    position,
                    normal,
                    tangents: frame(normal),
                }
            })
            .collect()
    }

    /// The distance from `x` to the surface (to the nearest point of a point set).
    #[must_use]
    pub fn distance(&self, x: &Vec3) -> f64 {
        let tri = self
            .triangles
            .iter()
            .map(|t| (closest_on_triangle(x, t) - x).norm());
        let pts = self.points.iter().map(|p| (p - x).norm());
        tri.chain(pts).fold(f64::INFINITY, f64::min)
    }

    /// The site of the surface nearest to `x`.
    pub(crate) fn nearest(&self, x: &Vec3) -> Site {
        let mut best = (f64::INFINITY, *x, Vec3::z());
        for t in &self.triangles {
            let c = closest_on_triangle(x, t);
            let d = (c - x).norm();
            if d < best.0 {
                best = (d, c, (t[1] - t[0]).cross(&(t[2] - t[0])).normalize());
            }
        }
        for p in &self.points {
            let d = (p - x).norm();
            if d < best.0 {
                best = (d, *p, Vec3::z());
            }
        }
        Site {
            position: best.1,
            normal: best.2,
            tangents: frame(best.2),
        }
    }
}

impl Surface {
    /// Where the line through `from` along `axis` (a body axis) meets the surface again, at
    /// least `min` away: the site farthest from `from`, its offset exactly along the axis (the
    /// other two coordinates are `from`'s). `None` when the line does not meet it again (on a
    /// point set: no other point on the line).
    pub(crate) fn along(&self, from: &Vec3, axis: usize, min: f64) -> Option<Site> {
        let mut best: Option<(f64, Site)> = None;
        let mut keep = |t: f64, normal: Vec3| {
            if t.abs() >= min.max(f64::MIN_POSITIVE) && best.as_ref().is_none_or(|b| t.abs() > b.0)
            {
                let mut position = *from;
                position[axis] += t;
                best = Some((
                    t.abs(),
                    Site {
                        position,
                        normal,
                        tangents: frame(normal),
                    },
                ));
            }
        };
        for [a, b, c] in &self.triangles {
            // The line from + t e meets the triangle's plane where n·(from + t e − a) = 0.
            let n = (b - a).cross(&(c - a));
            if n[axis] == 0.0 {
                continue;
            }
            let t = n.dot(&(a - from)) / n[axis];
            let mut x = *from;
            x[axis] += t;
            // Inside: the three edge tests of the point in the plane.
            let inside = [(a, b), (b, c), (c, a)]
                .iter()
                .all(|(p, q)| (*q - *p).cross(&(x - *p)).dot(&n) >= 0.0);
            if inside {
                keep(t, n.normalize());
            }
        }
        for p in &self.points {
            let d = p - from;
            let others = (0..3).filter(|&i| i != axis).all(|i| d[i] == 0.0);
            if others {
                keep(d[axis], Vec3::z());
            }
        }
        best.map(|b| b.1)
    }
}

/// The point of triangle `t` nearest to `p` (by the regions of the triangle's Voronoi diagram).
fn closest_on_triangle(p: &Vec3, t: &[Vec3; 3]) -> Vec3 {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// A small seeded generator (SplitMix64): the same seed, the same design.
#[derive(Debug, Clone)]
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in 0..n.
    pub(crate) fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two parallel unit squares 1 apart: from a point of one, the line along z meets the other
    /// exactly above it; along x it meets nothing again (the squares are open at their sides).
    #[test]
    fn the_line_along_an_axis_meets_the_surface_again() {
        let sq = |z: f64| {
            let p = |x: f64, y: f64| Vec3::new(x, y, z);
            [
                [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)],
                [p(0.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
            ]
        };
        let s = Surface::new([sq(0.0), sq(1.0)].concat(), Vec::new()).unwrap();
        let from = Vec3::new(0.3, 0.6, 0.0);
        let hit = s.along(&from, 2, 1e-3).unwrap();
        assert_eq!(hit.position, Vec3::new(0.3, 0.6, 1.0));
        assert!(s.along(&from, 0, 1e-3).is_none());
        // Nearer than the spacing: not an arm.
        assert!(s.along(&from, 2, 1.5).is_none());
    }

    /// The nearest point of a triangle, against a brute-force search over a fine grid of its
    /// points.
    #[test]
    fn the_nearest_point_of_a_triangle() {
        let t = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.2, 0.8, 0.3),
        ];
        let mut rng = Rng::new(3);
        for _ in 0..200 {
            let p = Vec3::new(
                rng.uniform() * 3.0 - 1.0,
                rng.uniform() * 3.0 - 1.0,
                rng.uniform() * 2.0 - 1.0,
            );
            let c = closest_on_triangle(&p, &t);
            let mut best = f64::INFINITY;
            let m = 200;
            for i in 0..=m {
                for j in 0..=(m - i) {
                    let (u, v) = (i as f64 / m as f64, j as f64 / m as f64);
                    let q = t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v;
                    best = best.min((q - p).norm());
                }
            }
            assert!(
                (c - p).norm() <= best + 1e-12,
                "{} vs {best}",
                (c - p).norm()
            );
            assert!((c - p).norm() >= best - 0.01);
        }
    }
}
