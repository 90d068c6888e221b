//! Particle ("droplet") hydraulic erosion, the method of game-terrain tools (Beyer 2015, after
//! Mei, Decaudin & Hu 2007's sediment-capacity model), parallel and reproducible.
//!
//! A droplet starts at a random point of the raster with some water and speed and no
//! sediment, then takes up to `lifetime` steps of length `s = min(dx, dy)` metres. At each
//! step, from its position `p`, direction `d`, speed `v`, water `w` and sediment `c`:
//!
//! ```text
//!   (h, g)  = height and gradient at p, bilinear in the cell around p
//!   d      <- normalise(inertia d - (1 - inertia) g)       (a random direction if zero)
//!   p'      = p + s d;  the droplet leaves the raster when p' is outside it
//!   dh      = h(p') - h
//!   C       = max(-dh / s, min_slope) s v w capacity         (sediment capacity, metres)
//!   if dh > 0 or c > C: deposit  min(dh, c) (uphill: fill the pit)  or  deposition (c - C),
//!                       on the 4 corners of p's cell with bilinear weights;
//!   else:               erode    min(erosion (C - c), -dh) from the nodes within `radius`
//!                       of p, weights max(0, radius - distance) normalised;
//!   v      <- sqrt(max(v^2 - gravity dh / s, 0));   w <- (1 - evaporation) w;   p <- p'
//! ```
//!
//! The border nodes are the base level: droplets neither erode nor deposit there (the brush
//! and the deposit weights are renormalised over the interior nodes), as the other eroders'
//! borders are fixed. Without it, droplets that run off the raster would lower its edge
//! without limit.
//!
//! A droplet that ends its life on the raster deposits what it still carries at its last
//! position; one that leaves carries its sediment out (reported as
//! [`DropletReport::carried_out`]). So the volume of the terrain changes exactly by what
//! leaves: `sum(h') dx dy = sum(h) dx dy - carried_out`, up to rounding.
//!
//! A droplet reads the heights with its own changes so far (an erosion it made is felt at its
//! next step). The model is explicit and not unconditionally stable: with many droplets per
//! node on steep ground, deposits can build spikes that later droplets dig around; the
//! defaults assume slopes of order 1 or less.
//!
//! # Reproducibility
//!
//! Droplets are numbered `0, 1, ..., count - 1`. Droplet `k`'s start is a pure function of
//! `(seed, k)`: the Philox block `[k, 0, PROCESS_DROPLETS, 0]` under the key of `seed` (its
//! first two words give the start, through [`rng::open01`](crate::rng::open01)); a random
//! direction at its step `t` (needed only where the surface is flat and the droplet at rest)
//! comes from block `[k, t, PROCESS_DROPLETS, 1]`.
//!
//! The result is defined as **the droplets run one after another in droplet order**, each on
//! the heights its predecessors left. To run them in parallel, droplets are taken in batches of
//! `batch`: every droplet of a batch runs at once on the heights at the batch's start,
//! recording the nodes it read and its changes; then, in droplet order, a droplet none of whose
//! read nodes was changed by an earlier droplet of the batch has gone exactly as it would have
//! in sequence, and its changes are added; any other is run again on the current heights
//! (optimistic concurrency). So the heights are a pure function of the input heights, the
//! parameters, `seed` and `count`: **the same bits for any batch size, any number of threads
//! and any machine** (square roots are IEEE-exact and the direction's sine and cosine come from
//! the pure-Rust libm). `batch` only sets how much work may be redone: droplets that meet often
//! (a small raster, a closed basin) are rerun more.

use rayon::prelude::*;

use super::field::{Domain, Field};
use super::raster::Raster;
use crate::error::{CoreError, Result};
use crate::rng::{key_for_seed, open01, philox4x64_10};

/// The process word of the droplets' draws: the ASCII bytes `"droplets"` read as a
/// little-endian u64, which no process of [`crate::rng`] (small integers) can equal.
pub const PROCESS_DROPLETS: u64 = u64::from_le_bytes(*b"droplets");

/// A droplet's parameters (see the module documentation for the model); the defaults are
/// Beyer's (2015) and the common game-terrain values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropletParams {
    /// How much of its direction a droplet keeps at each step, in [0, 1).
    pub inertia: f64,
    /// Sediment capacity factor, >= 0.
    pub capacity: f64,
    /// The smallest slope the capacity uses (so that flat ground still carries), >= 0.
    pub min_slope: f64,
    /// Fraction of the free capacity eroded per step, in [0, 1].
    pub erosion: f64,
    /// Fraction of the excess sediment deposited per step, in [0, 1].
    pub deposition: f64,
    /// Fraction of the water evaporated per step, in [0, 1).
    pub evaporation: f64,
    /// Gravity of the speed update, >= 0.
    pub gravity: f64,
    /// Radius of the erosion brush, metres, > 0 (default 3: three nodes at 1 m spacing).
    pub radius: f64,
    /// Most steps of a droplet, >= 1.
    pub lifetime: usize,
    /// Water a droplet starts with, > 0.
    pub initial_water: f64,
    /// Speed a droplet starts with, >= 0.
    pub initial_speed: f64,
}

impl Default for DropletParams {
    fn default() -> Self {
        DropletParams {
            inertia: 0.05,
            capacity: 4.0,
            min_slope: 0.01,
            erosion: 0.3,
            deposition: 0.3,
            evaporation: 0.01,
            gravity: 4.0,
            radius: 3.0,
            lifetime: 30,
            initial_water: 1.0,
            initial_speed: 1.0,
        }
    }
}

/// Checked droplet erosion on a raster.
#[derive(Debug, Clone, Copy)]
pub struct Droplets {
    raster: Raster,
    p: DropletParams,
    step: f64,
}

/// Volumes moved by a run (m^3: sums of height changes times `dx dy`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DropletReport {
    /// Volume taken from the terrain.
    pub eroded: f64,
    /// Volume put back on the terrain.
    pub deposited: f64,
    /// Volume carried off the raster by droplets that left it (`eroded - deposited`, up to
    /// rounding).
    pub carried_out: f64,
    /// Droplets run again because an earlier droplet of their batch changed a node they read
    /// (a measure of wasted parallel work: smaller batches, fewer reruns).
    pub reruns: u64,
}

/// One droplet's height changes, accumulated per node, the nodes whose heights it read, and
/// its volumes in height units (m).
#[derive(Default)]
struct Trace {
    changes: Changes,
    reads: Vec<u32>,
    /// Scratch: the brush's nodes and weights at the current step.
    brush: Vec<(usize, f64)>,
    eroded: f64,
    deposited: f64,
    carried_out: f64,
}

/// A droplet's own height changes: node -> accumulated change, an open-addressing table (so
/// that the droplet reads its own erosion and deposition as it goes) that also remembers the
/// order in which nodes were first changed (the order they are applied in).
#[derive(Default)]
struct Changes {
    /// Slot -> node, `EMPTY` when free; the length is a power of two (or 0).
    keys: Vec<u32>,
    /// Slot -> accumulated change.
    values: Vec<f64>,
    /// Slots in first-change order.
    order: Vec<u32>,
}

const EMPTY: u32 = u32::MAX;

impl Changes {
    #[inline]
    fn slot_of(keys: &[u32], node: u32) -> (usize, bool) {
        let mask = keys.len() - 1;
        // Fibonacci hashing: the top bits of the node index times 2^32 / phi.
        let bits = keys.len().trailing_zeros();
        let mut s = (node.wrapping_mul(0x9E37_79B9) >> (32 - bits)) as usize;
        loop {
            match keys[s] {
                k if k == node => return (s, true),
                EMPTY => return (s, false),
                _ => s = (s + 1) & mask,
            }
        }
    }

    /// The accumulated change at `node` (0 when unchanged).
    #[inline]
    fn get(&self, node: usize) -> f64 {
        if self.order.is_empty() {
            return 0.0;
        }
        match Self::slot_of(&self.keys, node as u32) {
            (s, true) => self.values[s],
            _ => 0.0,
        }
    }

    /// Add `dh` to `node`'s change.
    fn add(&mut self, node: usize, dh: f64) {
        if 2 * (self.order.len() + 1) > self.keys.len() {
            self.grow();
        }
        let (s, found) = Self::slot_of(&self.keys, node as u32);
        if found {
            self.values[s] += dh;
        } else {
            self.keys[s] = node as u32;
            self.values[s] = dh;
            self.order.push(s as u32);
        }
    }

    fn grow(&mut self) {
        let size = (2 * self.keys.len()).max(256);
        let mut keys = vec![EMPTY; size];
        let mut values = vec![0.0; size];
        let mut order = Vec::with_capacity(size / 2);
        for &old in &self.order {
            let node = self.keys[old as usize];
            let (s, _) = Self::slot_of(&keys, node);
            keys[s] = node;
            values[s] = self.values[old as usize];
            order.push(s as u32);
        }
        (self.keys, self.values, self.order) = (keys, values, order);
    }

    /// `(node, change)` in first-change order.
    fn entries(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.order
            .iter()
            .map(|&s| (self.keys[s as usize] as usize, self.values[s as usize]))
    }
}

impl Droplets {
    /// Droplets on `raster` (at least 3 x 3 nodes) with parameters `params`.
    pub fn new(raster: Raster, params: DropletParams) -> Result<Self> {
        if raster.rows() < 3 || raster.cols() < 3 {
            return Err(CoreError::invalid(
                "raster shape",
                "at least 3 x 3 for droplets",
                format!("{} x {}", raster.rows(), raster.cols()),
            ));
        }
        let p = params;
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        let below_one = |v: f64| (0.0..1.0).contains(&v);
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let checks: [(&'static str, f64, bool, &str); 10] = [
            ("inertia", p.inertia, below_one(p.inertia), "in [0, 1)"),
            (
                "capacity",
                p.capacity,
                non_negative(p.capacity),
                "finite and >= 0",
            ),
            (
                "min_slope",
                p.min_slope,
                non_negative(p.min_slope),
                "finite and >= 0",
            ),
            ("erosion", p.erosion, unit(p.erosion), "in [0, 1]"),
            ("deposition", p.deposition, unit(p.deposition), "in [0, 1]"),
            (
                "evaporation",
                p.evaporation,
                below_one(p.evaporation),
                "in [0, 1)",
            ),
            (
                "gravity",
                p.gravity,
                non_negative(p.gravity),
                "finite and >= 0",
            ),
            ("radius", p.radius, positive(p.radius), "finite and > 0"),
            (
                "initial_water",
                p.initial_water,
                positive(p.initial_water),
                "finite and > 0",
            ),
            (
                "initial_speed",
                p.initial_speed,
                non_negative(p.initial_speed),
                "finite and >= 0",
            ),
        ];
        for (name, value, ok, expected) in checks {
            if !ok {
                return Err(CoreError::invalid(name, expected, value));
            }
        }
        if p.lifetime == 0 {
            return Err(CoreError::invalid("lifetime", "at least 1", 0));
        }
        Ok(Droplets {
            raster,
            p,
            step: raster.dx().min(raster.dy()),
        })
    }

    /// Run droplets `0 .. count` of `seed` on `heights` (m, row-major, finite; updated in
    /// place), `batch` (>= 1) at a time in parallel (the result does not depend on it). On
    /// error `heights` is untouched.
    pub fn erode(
        &self,
        heights: &mut [f64],
        seed: u64,
        count: u64,
        batch: usize,
    ) -> Result<DropletReport> {
        self.raster.check_len("heights", heights.len())?;
        if batch == 0 {
            return Err(CoreError::invalid("batch", "at least 1", 0));
        }
        Field::per_node(heights).check_values("heights", Domain::Finite)?;
        let key = key_for_seed(seed);
        let mut totals = DropletReport::default();
        // Nodes changed by the droplets committed so far in the current batch.
        let mut dirty = vec![0u64; heights.len().div_ceil(64)];
        let mut touched: Vec<usize> = Vec::new();
        let is_dirty = |dirty: &[u64], i: usize| dirty[i >> 6] >> (i & 63) & 1 == 1;
        let mut start = 0u64;
        while start < count {
            let end = count.min(start.saturating_add(batch as u64));
            let heights_now: &[f64] = heights;
            let traces: Vec<Trace> = (start..end)
                .into_par_iter()
                .map(|k| self.run(heights_now, key, k))
                .collect();
            for (k, trace) in (start..end).zip(traces) {
                // A droplet that read a node an earlier droplet of the batch changed would have
                // gone otherwise in droplet order: run it again on the heights as they are now.
                let stale = trace.reads.iter().any(|&i| is_dirty(&dirty, i as usize));
                let trace = if stale {
                    totals.reruns += 1;
                    self.run(heights, key, k)
                } else {
                    trace
                };
                for (i, dh) in trace.changes.entries() {
                    heights[i] += dh;
                    if !is_dirty(&dirty, i) {
                        dirty[i >> 6] |= 1 << (i & 63);
                        touched.push(i);
                    }
                }
                totals.eroded += trace.eroded;
                totals.deposited += trace.deposited;
                totals.carried_out += trace.carried_out;
            }
            for i in touched.drain(..) {
                dirty[i >> 6] = 0;
            }
            start = end;
        }
        let area = self.raster.cell_area();
        Ok(DropletReport {
            eroded: totals.eroded * area,
            deposited: totals.deposited * area,
            carried_out: totals.carried_out * area,
            reruns: totals.reruns,
        })
    }

    /// Droplet `k`'s life on the heights `h`.
    fn run(&self, h: &[f64], key: [u64; 2], k: u64) -> Trace {
        let p = &self.p;
        let (xmax, ymax) = self.extent();
        let start = philox4x64_10([k, 0, PROCESS_DROPLETS, 0], key);
        let (mut x, mut y) = (open01(start[0]) * xmax, open01(start[1]) * ymax);
        let (mut dx, mut dy) = (0.0f64, 0.0f64);
        let (mut speed, mut water, mut sediment) = (p.initial_speed, p.initial_water, 0.0f64);
        let mut trace = Trace::default();
        let (mut height, mut gx, mut gy) = self.sample(h, &mut trace, x, y);
        let mut left = false;
        for t in 0..p.lifetime {
            dx = p.inertia * dx - (1.0 - p.inertia) * gx;
            dy = p.inertia * dy - (1.0 - p.inertia) * gy;
            let len = (dx * dx + dy * dy).sqrt();
            if len > 0.0 && len.is_finite() {
                dx /= len;
                dy /= len;
            } else {
                let w = philox4x64_10([k, t as u64, PROCESS_DROPLETS, 1], key)[0];
                let (s, c) = libm::sincos(std::f64::consts::TAU * open01(w));
                dx = c;
                dy = s;
            }
            let (nx, ny) = (x + self.step * dx, y + self.step * dy);
            if !(0.0..=xmax).contains(&nx) || !(0.0..=ymax).contains(&ny) {
                left = true;
                break;
            }
            let (next, _, _) = self.sample(h, &mut trace, nx, ny);
            let dh = next - height;
            let cap = (-dh / self.step).max(p.min_slope) * self.step * speed * water * p.capacity;
            if dh > 0.0 || sediment > cap {
                let amount = if dh > 0.0 {
                    dh.min(sediment)
                } else {
                    (sediment - cap) * p.deposition
                };
                sediment -= amount;
                self.deposit(x, y, amount, &mut trace);
            } else {
                let amount = ((cap - sediment) * p.erosion).min(-dh);
                sediment += self.erode_at(x, y, amount, &mut trace);
            }
            speed = (speed * speed - dh / self.step * p.gravity).max(0.0).sqrt();
            water *= 1.0 - p.evaporation;
            (x, y) = (nx, ny);
            // The new position as the droplet's own changes of this step left it.
            (height, gx, gy) = self.sample(h, &mut trace, x, y);
        }
        if left {
            trace.carried_out = sediment;
        } else {
            self.deposit(x, y, sediment, &mut trace);
        }
        trace
    }

    /// The largest x and y of the raster (m).
    fn extent(&self) -> (f64, f64) {
        let r = &self.raster;
        (
            (r.cols() - 1) as f64 * r.dx(),
            (r.rows() - 1) as f64 * r.dy(),
        )
    }

    /// The cell `(row, col)` of its lower-left node around `(x, y)` (inside the extent) and
    /// the fractions `(u, v)` across it.
    #[inline]
    fn cell(&self, x: f64, y: f64) -> (usize, usize, f64, f64) {
        let r = &self.raster;
        let (fx, fy) = (x / r.dx(), y / r.dy());
        let c = (fx.floor() as usize).min(r.cols() - 2);
        let row = (fy.floor() as usize).min(r.rows() - 2);
        (row, c, fx - c as f64, fy - row as f64)
    }

    /// Bilinear height and gradient (m/m) at `(x, y)` of the heights `h` plus the droplet's
    /// own changes; the 4 nodes read join the trace's reads.
    #[inline]
    fn sample(&self, h: &[f64], trace: &mut Trace, x: f64, y: f64) -> (f64, f64, f64) {
        let cols = self.raster.cols();
        let (r, c, u, v) = self.cell(x, y);
        let i = r * cols + c;
        trace
            .reads
            .extend([i, i + 1, i + cols, i + cols + 1].map(|j| j as u32));
        let changes = &trace.changes;
        let at = |j: usize| h[j] + changes.get(j);
        let (h00, h01, h10, h11) = (at(i), at(i + 1), at(i + cols), at(i + cols + 1));
        let gx = ((h01 - h00) * (1.0 - v) + (h11 - h10) * v) / self.raster.dx();
        let gy = ((h10 - h00) * (1.0 - u) + (h11 - h01) * u) / self.raster.dy();
        let height = (h00 * (1.0 - u) + h01 * u) * (1.0 - v) + (h10 * (1.0 - u) + h11 * u) * v;
        (height, gx, gy)
    }

    /// Whether node `(row, col)` is on the raster's border (the base level: never changed).
    #[inline]
    fn is_border(&self, row: usize, col: usize) -> bool {
        row == 0 || col == 0 || row == self.raster.rows() - 1 || col == self.raster.cols() - 1
    }

    /// The interior node nearest to `(x, y)`.
    fn nearest_interior(&self, x: f64, y: f64) -> usize {
        let r = &self.raster;
        let row = ((y / r.dy()).round() as usize).clamp(1, r.rows() - 2);
        let col = ((x / r.dx()).round() as usize).clamp(1, r.cols() - 2);
        row * r.cols() + col
    }

    /// The interior corners of the cell around `(x, y)` and their bilinear weights
    /// normalised over them (the nearest interior node alone when they weigh nothing).
    fn corner_weights(&self, x: f64, y: f64) -> ([(usize, f64); 4], usize) {
        let cols = self.raster.cols();
        let (r, c, u, v) = self.cell(x, y);
        let corners = [
            (r, c, (1.0 - u) * (1.0 - v)),
            (r, c + 1, u * (1.0 - v)),
            (r + 1, c, (1.0 - u) * v),
            (r + 1, c + 1, u * v),
        ];
        let mut out = [(0usize, 0.0f64); 4];
        let mut n = 0;
        let mut total = 0.0;
        for (row, col, w) in corners {
            if w > 0.0 && !self.is_border(row, col) {
                out[n] = (row * cols + col, w);
                total += w;
                n += 1;
            }
        }
        if n == 0 {
            return (
                [
                    (self.nearest_interior(x, y), 1.0),
                    (0, 0.0),
                    (0, 0.0),
                    (0, 0.0),
                ],
                1,
            );
        }
        for item in &mut out[..n] {
            item.1 /= total;
        }
        (out, n)
    }

    /// Put `amount` (m) on the interior corners of the cell around `(x, y)`, bilinear weights.
    fn deposit(&self, x: f64, y: f64, amount: f64, trace: &mut Trace) {
        if amount <= 0.0 {
            return;
        }
        let (corners, n) = self.corner_weights(x, y);
        for &(node, w) in &corners[..n] {
            let dh = amount * w;
            trace.changes.add(node, dh);
            trace.deposited += dh;
        }
    }

    /// Take `amount` (m) from the interior nodes within the brush radius of `(x, y)`, weights
    /// `radius - distance` normalised (the cell's interior corners, bilinearly, when no
    /// interior node is strictly inside the brush); returns what was taken.
    fn erode_at(&self, x: f64, y: f64, amount: f64, trace: &mut Trace) -> f64 {
        if amount <= 0.0 {
            return 0.0;
        }
        let r = &self.raster;
        let radius = self.p.radius;
        let rows_span = (((y - radius) / r.dy()).ceil().max(1.0) as usize)
            ..=(((y + radius) / r.dy()).floor().max(0.0) as usize).min(r.rows() - 2);
        let cols_span = (((x - radius) / r.dx()).ceil().max(1.0) as usize)
            ..=(((x + radius) / r.dx()).floor().max(0.0) as usize).min(r.cols() - 2);
        let mut brush = std::mem::take(&mut trace.brush);
        brush.clear();
        let mut total = 0.0;
        for row in rows_span {
            let ey = row as f64 * r.dy() - y;
            for col in cols_span.clone() {
                let ex = col as f64 * r.dx() - x;
                let w = radius - (ex * ex + ey * ey).sqrt();
                if w > 0.0 {
                    brush.push((row * r.cols() + col, w));
                    total += w;
                }
            }
        }
        let mut taken = 0.0;
        if total > 0.0 {
            for &(node, w) in &brush {
                let dh = amount * (w / total);
                trace.changes.add(node, -dh);
                taken += dh;
            }
        } else {
            let (corners, n) = self.corner_weights(x, y);
            for &(node, w) in &corners[..n] {
                let dh = amount * w;
                trace.changes.add(node, -dh);
                taken += dh;
            }
        }
        trace.brush = brush;
        trace.eroded += taken;
        taken
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rough tilted surface: noise on a plane falling towards row 0.
    fn terrain(rows: usize, cols: usize, dx: f64, dy: f64) -> Vec<f64> {
        let key = key_for_seed(99);
        (0..rows * cols)
            .map(|i| {
                let w = philox4x64_10([i as u64, 7, 7, 7], key)[0];
                (i / cols) as f64 * dy * 0.05 + (i % cols) as f64 * dx * 0.01 + 2.0 * open01(w)
            })
            .collect()
    }

    fn sum(h: &[f64]) -> f64 {
        h.iter().sum()
    }

    /// The terrain's volume changes by what the droplets carried off, and the report's
    /// volumes balance.
    #[test]
    fn volume_changes_by_what_leaves() {
        let (rows, cols, dx, dy) = (64, 80, 2.0, 3.0);
        let raster = Raster::new(rows, cols, dx, dy).unwrap();
        let start = terrain(rows, cols, dx, dy);
        let mut h = start.clone();
        let params = DropletParams {
            radius: 5.0,
            ..DropletParams::default()
        };
        let report = Droplets::new(raster, params)
            .unwrap()
            .erode(&mut h, 5, 4000, 64)
            .unwrap();
        assert!(report.eroded > 0.0 && report.deposited > 0.0 && report.carried_out > 0.0);
        let change = (sum(&h) - sum(&start)) * dx * dy;
        let scale = report.eroded;
        assert!(
            (change + report.carried_out).abs() < 1e-9 * scale,
            "{change} {report:?}"
        );
        assert!((report.eroded - report.deposited - report.carried_out).abs() < 1e-9 * scale);
    }

    /// In a closed bowl no droplet leaves: the volume is conserved.
    #[test]
    fn a_bowl_keeps_its_volume() {
        let (rows, cols) = (50, 50);
        let raster = Raster::new(rows, cols, 1.0, 1.0).unwrap();
        let start: Vec<f64> = (0..rows * cols)
            .map(|i| {
                let (r, c) = ((i / cols) as f64 - 24.5, (i % cols) as f64 - 24.5);
                0.02 * (r * r + c * c)
            })
            .collect();
        let mut h = start.clone();
        let params = DropletParams {
            inertia: 0.0,
            lifetime: 200,
            ..DropletParams::default()
        };
        let report = Droplets::new(raster, params)
            .unwrap()
            .erode(&mut h, 1, 2000, 100)
            .unwrap();
        assert_eq!(report.carried_out, 0.0);
        assert!(report.eroded > 0.0);
        assert!((sum(&h) - sum(&start)).abs() < 1e-9 * report.eroded);
    }

    /// The same bits for a seed whatever the number of threads or the batch size (the result
    /// is the sequential one); another seed gives another terrain.
    #[test]
    fn reproducible_for_a_seed_and_independent_of_threads() {
        let (rows, cols) = (40, 45);
        let raster = Raster::new(rows, cols, 1.0, 1.0).unwrap();
        let start = terrain(rows, cols, 1.0, 1.0);
        let droplets = Droplets::new(raster, DropletParams::default()).unwrap();
        let run = |seed, batch, threads| {
            let mut h = start.clone();
            let report = crate::threads::with_threads(Some(threads), || {
                droplets.erode(&mut h, seed, 3000, batch)
            })
            .unwrap()
            .unwrap();
            (h, report)
        };
        let (a, ra) = run(3, 128, 1);
        let (b, rb) = run(3, 128, 4);
        assert_eq!(a, b);
        assert_eq!(ra, rb);
        assert!(ra.reruns > 0, "droplets met on this small raster");
        assert_eq!(run(3, 1, 2).1.reruns, 0);
        assert_ne!(a, run(4, 128, 2).0);
        assert_eq!(a, run(3, 1, 1).0);
        assert_eq!(a, run(3, 7, 3).0);
        assert_eq!(a, run(3, 5000, 2).0);
        assert_ne!(a, start);
    }

    /// Droplets carve: the mean height of the surface drops and the lowest valley deepens.
    #[test]
    fn droplets_carve_valleys() {
        let (rows, cols) = (60, 60);
        let raster = Raster::new(rows, cols, 1.0, 1.0).unwrap();
        let start = terrain(rows, cols, 1.0, 1.0);
        let mut h = start.clone();
        Droplets::new(raster, DropletParams::default())
            .unwrap()
            .erode(&mut h, 11, 20_000, 256)
            .unwrap();
        assert!(sum(&h) < sum(&start));
        let deepest = h
            .iter()
            .zip(&start)
            .map(|(a, b)| b - a)
            .fold(0.0f64, f64::max);
        assert!(deepest > 0.1, "{deepest}");
    }

    #[test]
    fn bad_input_is_an_error() {
        let raster = Raster::new(4, 4, 1.0, 1.0).unwrap();
        let bad = |p: DropletParams| Droplets::new(raster, p).unwrap_err().to_string();
        let d = DropletParams::default();
        assert!(bad(DropletParams { inertia: 1.0, ..d }).starts_with("inertia"));
        assert!(bad(DropletParams { radius: 0.0, ..d }).starts_with("radius"));
        assert!(bad(DropletParams { lifetime: 0, ..d }).starts_with("lifetime"));
        assert!(bad(DropletParams {
            erosion: f64::NAN,
            ..d
        })
        .starts_with("erosion"));
        assert!(Droplets::new(Raster::new(2, 4, 1.0, 1.0).unwrap(), d).is_err());
        let drops = Droplets::new(raster, d).unwrap();
        assert!(drops.erode(&mut [0.0; 16], 1, 10, 0).is_err());
        assert!(drops.erode(&mut [0.0; 15], 1, 10, 1).is_err());
        let mut h = [0.0; 16];
        h[9] = f64::INFINITY;
        assert!(drops
            .erode(&mut h, 1, 10, 1)
            .unwrap_err()
            .to_string()
            .contains("at node 9"));
    }
}
