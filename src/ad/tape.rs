//! Reverse mode over the dual program: a tape records one evaluation in
//! [`Taped<L>`] (a [`Dual<L>`] value, L tangent lanes, and its place on the
//! tape), and a reverse sweep seeded on recorded values gives, at every
//! input, the adjoint of its value part and of each lane.
//!
//! For an evaluation y = g(z) with lanes ż_l = δ_l (so ẏ_l = J δ_l, J = ∂g/∂z)
//! and seeds (v̄, ω_l) on the outputs, the sweep differentiates
//! s = v̄ᵀ y + Σ_l ω_lᵀ ẏ_l: the lane adjoints at the inputs are Jᵀ ω_l and the
//! value-part adjoints are Jᵀ v̄ + ∇_z (Σ_l ω_lᵀ J δ_l), the contraction of the
//! second derivatives of g with the directions and seeds (v̄ = 0 leaves only
//! that). With L = 0 it is plain first-order reverse mode: the gradient of
//! an `f64` function. Several sweeps with other seeds reuse one recording.
//!
//! Every operation is z = φ(a, b) of at most two operands, and its lanes are
//! ż_l = φ_a ȧ_l + φ_b ḃ_l. A node stores what the sweep needs of it and
//! nothing else: its operands by index, the first partials (φ_a, φ_b) and,
//! with lanes, the second partials (φ_aa, φ_ab, φ_bb) and its own lanes ż
//! (for the nodes it is an operand of), all formed when it is recorded. The
//! sweep is then one loop over the nodes, whatever their operation:
//!
//!   ā_l += φ_a z̄_l,  ā += φ_a z̄ + φ_aa (z̄_l · ȧ_l) + φ_ab (z̄_l · ḃ_l)
//!
//! (and the same for b), its one branch the nodes without second partials
//! (sums, differences, inputs), whose contractions it skips with the
//! operands' lanes they would read. What reaches none of a sweep's outputs
//! can be dropped from a recording first ([`Tape::retain_reaching`]), and
//! its partial sums folded into the sums they are terms of
//! ([`Tape::retain_reaching_and_fold`]): a sum then has as many operands as
//! terms, those beyond two kept beside the nodes ([`ExtraTerms`]), and
//! passes the same first partials (a sum has no second ones).
//! Node 0 is a sink standing for every constant
//! operand (no lanes, its adjoint never read), so a one-operand operation is
//! a two-operand one with φ_b = 0. Linear operations with a constant record
//! no node: a value plus a constant shares its operand's node (same lanes,
//! same adjoint), and a value times a constant (a negation, a division by a
//! constant, a change of units) is its operand's node with a scale k that
//! the next recorded operation folds into its partials (φ_a k_a, φ_aa k_a²,
//! φ_ab k_a k_b, ...). Operations whose operands are all constants, and
//! products with a constant zero, record nothing.
//!
//! The value of every operation is `Dual<L>`'s own, so the value parts are
//! bit for bit what `Dual<L>` computes.
//!
//! How operations reach the tape: through a thread-local that
//! [`Tape::record`] sets for the duration of its closure (and restores on
//! exit, also on a panic). Each value carries only its node index and the
//! number of its recording (no pointer), so `Taped` stays a plain `Copy`,
//! `Send` value and an operation costs one thread-local read. A value used
//! outside its recording (after it, on another thread, in another recording)
//! is a panic, never a silent wrong derivative. Memory is kept across
//! recordings: in steady state recording and sweeping allocate nothing.

use super::{Dual, Scalar};
use std::cell::Cell;
use std::marker::PhantomData;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use std::sync::atomic::{AtomicU32, Ordering};

/// A `Dual<L>` evaluated on a tape (module header).
#[derive(Debug, Clone, Copy)]
pub struct Taped<const L: usize> {
    value: Dual<L>,
    /// The node holding this value's lanes and adjoint (0, the sink, for a constant).
    index: u32,
    /// The recording the node belongs to; 0 for a constant, on no tape.
    recording: u32,
    /// k of value = k · node (in lanes and adjoints): a scaling, a negation
    /// is no node of its own. 0 for a constant.
    scale: f64,
}

/// The adjoint of one `Dual<L>`: of its value part and of each lane. Also a
/// seed of the reverse sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adjoint<const L: usize> {
    pub value: f64,
    pub lanes: [f64; L],
}

impl<const L: usize> Default for Adjoint<L> {
    fn default() -> Self {
        Adjoint {
            value: 0.0,
            lanes: [0.0; L],
        }
    }
}

impl<const L: usize> Adjoint<L> {
    /// A seed on the lanes only (the value part's seed zero).
    pub fn lanes(lanes: [f64; L]) -> Self {
        Adjoint { value: 0.0, lanes }
    }

    /// A seed on the value part only.
    pub fn value(value: f64) -> Self {
        Adjoint {
            value,
            lanes: [0.0; L],
        }
    }
}

/// One recorded operation z = φ(a, b): its operands, first and second
/// partials (the second ones kept at every L, so that a recording without
/// lanes can be swept to second order with lanes given afterwards:
/// [`Tape::second_order`]).
#[derive(Debug, Clone, Copy)]
struct Node {
    operands: [u32; 2],
    /// φ_a, φ_b.
    partials: [f64; 2],
    /// φ_aa, φ_ab, φ_bb.
    curvature: [f64; 3],
}

/// The sink: node 0, the operand of every constant.
const SINK: u32 = 0;

/// One recording: what the operations append to.
struct Recording<const L: usize> {
    nodes: Vec<Node>,
    /// ż_l, one per node when L > 0, empty otherwise.
    second: Vec<[f64; L]>,
    inputs: Vec<u32>,
    /// The terms of the sums [`Tape::retain_reaching_and_fold`] formed beyond their
    /// first two (none before).
    extra: ExtraTerms,
    id: u32,
}

/// The terms of linear nodes beyond the two a [`Node`] holds: node i's are
/// `terms[ends[i]..ends[i + 1]]` once a recording is folded
/// ([`Tape::retain_reaching_and_fold`]); `ends` is empty (no node has any) before.
#[derive(Default)]
struct ExtraTerms {
    ends: Vec<u32>,
    terms: Vec<(u32, f64)>,
}

impl ExtraTerms {
    /// Node i's terms beyond its two, each (operand, φ).
    #[inline(always)]
    fn of(&self, i: usize) -> &[(u32, f64)] {
        if self.ends.is_empty() {
            &[]
        } else {
            &self.terms[self.ends[i] as usize..self.ends[i + 1] as usize]
        }
    }

    fn clear(&mut self) {
        self.ends.clear();
        self.terms.clear();
    }
}

impl<const L: usize> Recording<L> {
    #[inline(always)]
    fn push(
        &mut self,
        operands: [u32; 2],
        partials: [f64; 2],
        curvature: [f64; 3],
        lanes: &[f64; L],
    ) -> u32 {
        let index = self.nodes.len();
        assert!(index < u32::MAX as usize, "tape longer than 2³² − 1 nodes");
        self.nodes.push(Node {
            operands,
            partials,
            curvature,
        });
        if L > 0 {
            self.second.push(*lanes);
        }
        index as u32
    }
}

/// The recording operations append to on this thread (module header).
#[derive(Clone, Copy)]
struct Active {
    recording: *mut (),
    lanes: usize,
    id: u32,
}

const INACTIVE: Active = Active {
    recording: std::ptr::null_mut(),
    lanes: 0,
    id: 0,
};

thread_local! {
    static ACTIVE: Cell<Active> = const { Cell::new(INACTIVE) };
}

/// Recording numbers, unique in the process (0 is never one).
static NEXT_RECORDING: AtomicU32 = AtomicU32::new(1);

fn next_recording() -> u32 {
    loop {
        let id = NEXT_RECORDING.fetch_add(1, Ordering::Relaxed);
        if id != 0 {
            return id;
        }
    }
}

#[cold]
#[inline(never)]
fn outside_recording() -> ! {
    panic!(
        "a taped value was used outside its recording (after it ended, on another thread, or in another recording)"
    )
}

/// Runs `f` on the active recording of this thread and its number, which
/// `accept` must accept, with L lanes.
#[inline(always)]
fn on_active<const L: usize, R>(
    accept: impl FnOnce(u32) -> bool,
    f: impl FnOnce(&mut Recording<L>, u32) -> R,
) -> R {
    let active = ACTIVE.with(Cell::get);
    if !accept(active.id) || active.lanes != L || active.recording.is_null() {
        outside_recording();
    }
    // SAFETY: `active` was set by `Tape::record` from the `&mut Recording<L>`
    // (L = `active.lanes`, checked above) of a tape it holds mutably borrowed
    // until it restores the previous `Active` (its guard, also on unwinding),
    // so the pointer is valid and nothing else reaches that recording while it
    // is set: the closure of `record` gets no reference to the tape, only this
    // thread reads this thread-local, and `f` (the appends of this module)
    // calls no code that could reach `ACTIVE` again.
    f(
        unsafe { &mut *(active.recording as *mut Recording<L>) },
        active.id,
    )
}

/// Appends a node with operands `a`, `b` (each a value of the active
/// recording or a constant, not both constants) to the active recording.
#[inline(always)]
fn record<const L: usize>(
    a: &Taped<L>,
    b: &Taped<L>,
    value: Dual<L>,
    partials: [f64; 2],
    curvature: [f64; 3],
) -> Taped<L> {
    let on = |x: &Taped<L>, id: u32| x.recording == 0 || x.recording == id;
    on_active(
        |id| on(a, id) && on(b, id),
        |r, id| record_on(r, id, a, b, value, partials, curvature),
    )
}

#[inline(always)]
fn record_on<const L: usize>(
    r: &mut Recording<L>,
    id: u32,
    a: &Taped<L>,
    b: &Taped<L>,
    value: Dual<L>,
    partials: [f64; 2],
    curvature: [f64; 3],
) -> Taped<L> {
    let (ka, kb) = (a.scale, b.scale);
    let index = r.push(
        [a.index, b.index],
        [partials[0] * ka, partials[1] * kb],
        [
            curvature[0] * ka * ka,
            curvature[1] * ka * kb,
            curvature[2] * kb * kb,
        ],
        &value.eps,
    );
    Taped {
        value,
        index,
        recording: id,
        scale: 1.0,
    }
}

impl<const L: usize> Taped<L> {
    /// The constant sink operand of a one-operand operation.
    const NONE: Self = Taped {
        value: Dual {
            re: 0.0,
            eps: [0.0; L],
        },
        index: SINK,
        recording: 0,
        scale: 0.0,
    };

    /// The value and its lanes.
    #[inline]
    pub fn dual(&self) -> Dual<L> {
        self.value
    }

    /// Whether the value is on a tape (false for a constant).
    #[inline]
    pub fn is_recorded(&self) -> bool {
        self.recording != 0
    }

    #[inline(always)]
    fn constant_value(value: Dual<L>) -> Self {
        Taped {
            value,
            index: SINK,
            recording: 0,
            scale: 0.0,
        }
    }

    /// `value` on this value's node: the same lanes and adjoint (x ± k, |x|
    /// for x ≥ 0, a clamp inside its bounds). A constant stays one.
    #[inline(always)]
    fn shared(self, value: Dual<L>) -> Self {
        Taped { value, ..self }
    }

    /// `value` = φ(self) with φ′ and φ″ from `derivatives` (called only on a tape).
    #[inline(always)]
    fn unary(self, value: Dual<L>, derivatives: impl FnOnce() -> (f64, f64)) -> Self {
        if self.recording == 0 {
            return Self::constant_value(value);
        }
        let (d1, d2) = derivatives();
        record(&self, &Self::NONE, value, [d1, 0.0], [d2, 0.0, 0.0])
    }

    /// `value` = self · k (plus a constant): this value's node, scaled.
    #[inline(always)]
    fn scaled(self, k: f64, value: Dual<L>) -> Self {
        Taped {
            value,
            scale: self.scale * k,
            ..self
        }
    }

    /// `value` = φ(self, o) with the first and second partials from
    /// `derivatives` (called only on a tape).
    #[inline(always)]
    fn binary(
        self,
        o: Self,
        value: Dual<L>,
        derivatives: impl FnOnce() -> ([f64; 2], [f64; 3]),
    ) -> Self {
        if self.recording == 0 && o.recording == 0 {
            return Self::constant_value(value);
        }
        let (d1, d2) = derivatives();
        record(&self, &o, value, d1, d2)
    }

    /// A constant whose value part is zero.
    #[inline(always)]
    fn is_constant_zero(&self) -> bool {
        self.recording == 0 && self.value.re == 0.0
    }
}

impl<const L: usize> PartialEq for Taped<L> {
    /// Equal values (value part and lanes), as `Dual<L>` compares.
    #[inline]
    fn eq(&self, o: &Self) -> bool {
        self.value == o.value
    }
}

impl<const L: usize> Default for Taped<L> {
    #[inline]
    fn default() -> Self {
        Self::constant(0.0)
    }
}

impl<const L: usize> Add for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let value = self.value + o.value;
        if o.recording == 0 {
            self.shared(value)
        } else if self.recording == 0 {
            o.shared(value)
        } else {
            record(&self, &o, value, [1.0, 1.0], [0.0; 3])
        }
    }
}

impl<const L: usize> Sub for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let value = self.value - o.value;
        if o.recording == 0 {
            self.shared(value)
        } else if self.recording == 0 {
            o.scaled(-1.0, value)
        } else {
            record(&self, &o, value, [1.0, -1.0], [0.0; 3])
        }
    }
}

impl<const L: usize> Mul for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let value = self.value * o.value;
        let (a, b) = (self.value.re, o.value.re);
        if self.recording == 0 {
            if a == 0.0 {
                Self::constant_value(value)
            } else {
                o.scaled(a, value)
            }
        } else if o.recording == 0 {
            if b == 0.0 {
                Self::constant_value(value)
            } else {
                self.scaled(b, value)
            }
        } else {
            record(&self, &o, value, [b, a], [0.0, 1.0, 0.0])
        }
    }
}

impl<const L: usize> Div for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let value = self.value / o.value;
        if o.recording == 0 {
            return self.scaled(1.0 / o.value.re, value);
        }
        if self.is_constant_zero() {
            return Self::constant_value(value);
        }
        // ∂(a/b)/∂a = 1/b, ∂/∂b = −q/b; ∂²/∂a∂b = −1/b², ∂²/∂b² = 2q/b²
        let (q, b) = (value.re, o.value.re);
        let inv = 1.0 / b;
        record(
            &self,
            &o,
            value,
            [inv, -q * inv],
            [0.0, -inv * inv, 2.0 * q * inv * inv],
        )
    }
}

impl<const L: usize> Neg for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.scaled(-1.0, -self.value)
    }
}

impl<const L: usize> AddAssign for Taped<L> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const L: usize> SubAssign for Taped<L> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<const L: usize> MulAssign for Taped<L> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const L: usize> Add<f64> for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, k: f64) -> Self {
        self.shared(self.value + k)
    }
}

impl<const L: usize> Sub<f64> for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, k: f64) -> Self {
        self.shared(self.value - k)
    }
}

impl<const L: usize> Mul<f64> for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, k: f64) -> Self {
        let value = self.value * k;
        if k == 0.0 {
            Self::constant_value(value)
        } else {
            self.scaled(k, value)
        }
    }
}

impl<const L: usize> Div<f64> for Taped<L> {
    type Output = Self;
    #[inline(always)]
    fn div(self, k: f64) -> Self {
        self.scaled(1.0 / k, self.value / k)
    }
}

impl<const L: usize> Scalar for Taped<L> {
    const DERIVATIVES: bool = true;

    #[inline]
    fn constant(v: f64) -> Self {
        Self::constant_value(Dual::constant(v))
    }
    #[inline]
    fn value(self) -> f64 {
        self.value.re
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        // sin″ = −sin, cos″ = −cos
        let (s, c) = self.value.sin_cos();
        (
            self.unary(s, || (c.re, -s.re)),
            self.unary(c, || (-s.re, -c.re)),
        )
    }
    #[inline]
    fn sin(self) -> Self {
        let s = self.value.sin();
        let x = self.value.re;
        self.unary(s, || (x.cos(), -s.re))
    }
    #[inline]
    fn cos(self) -> Self {
        let c = self.value.cos();
        let x = self.value.re;
        self.unary(c, || (-x.sin(), -c.re))
    }
    #[inline]
    fn tan(self) -> Self {
        let t = self.value.tan();
        self.unary(t, || {
            let d1 = 1.0 + t.re * t.re;
            (d1, 2.0 * t.re * d1)
        })
    }
    #[inline]
    fn sqrt(self) -> Self {
        // (√x)′ = 1/(2√x), (√x)″ = −(√x)′/(2x); at 0 both taken as 0, as
        // the forward duals take the first (`ad::dual`)
        let r = self.value.sqrt();
        let x = self.value.re;
        self.unary(r, || {
            if r.re == 0.0 {
                return (0.0, 0.0);
            }
            let d1 = 0.5 / r.re;
            (d1, -d1 / (2.0 * x))
        })
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        // z = atan2(y, x): ∂z/∂y = x/r², ∂z/∂x = −y/r² (r² = x² + y²);
        // ∂²z/∂y² = −m, ∂²z/∂y∂x = h, ∂²z/∂x² = m
        let value = self.value.atan2(x.value);
        let (yv, xv) = (self.value.re, x.value.re);
        self.binary(x, value, || {
            // at the origin the angle has no derivative: taken as 0, as the
            // forward duals take it
            let r2 = xv * xv + yv * yv;
            if r2 == 0.0 {
                return ([0.0, 0.0], [0.0, 0.0, 0.0]);
            }
            let inv = 1.0 / r2;
            let m = 2.0 * xv * yv * inv * inv;
            let h = (yv * yv - xv * xv) * inv * inv;
            ([xv * inv, -yv * inv], [-m, h, m])
        })
    }
    #[inline]
    fn asin(self) -> Self {
        // asin′ = (1 − x²)^(−1/2), asin″ = x (1 − x²)^(−3/2)
        let x = self.value.re;
        self.unary(self.value.asin(), || {
            let d1 = 1.0 / (1.0 - x * x).sqrt();
            (d1, x * d1 * d1 * d1)
        })
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        let x = self.value.re;
        self.unary(self.value.powi(n), || match n {
            0 => (0.0, 0.0),
            1 => (1.0, 0.0),
            2 => (2.0 * x, 2.0),
            _ => (
                n as f64 * x.powi(n - 1),
                n as f64 * (n - 1) as f64 * x.powi(n - 2),
            ),
        })
    }
    #[inline]
    fn abs(self) -> Self {
        let value = self.value.abs();
        if self.value.re < 0.0 {
            self.scaled(-1.0, value)
        } else {
            self.shared(value)
        }
    }
    #[inline]
    fn to_degrees(self) -> Self {
        self.scaled(180.0 / std::f64::consts::PI, self.value.to_degrees())
    }
    #[inline]
    fn to_radians(self) -> Self {
        self.scaled(std::f64::consts::PI / 180.0, self.value.to_radians())
    }
    #[inline]
    fn max_value(self, c: f64) -> Self {
        let value = self.value.max_value(c);
        if self.value.re >= c || c.is_nan() {
            self.shared(value)
        } else {
            Self::constant_value(value)
        }
    }
    #[inline]
    fn clamp_value(self, lo: f64, hi: f64) -> Self {
        let value = self.value.clamp_value(lo, hi);
        let v = self.value.re;
        if v < lo || v > hi {
            Self::constant_value(value)
        } else {
            self.shared(value)
        }
    }
    #[inline]
    fn sub_from(self, k: f64) -> Self {
        self.scaled(-1.0, self.value.sub_from(k))
    }
    #[inline]
    fn div_from(self, k: f64) -> Self {
        // z = k/x: z′ = −z/x, z″ = 2z/x² = −2z′/x
        let value = self.value.div_from(k);
        let x = self.value.re;
        self.unary(value, || {
            let d1 = -value.re / x;
            (d1, -2.0 * d1 / x)
        })
    }
}

/// Permission to register inputs, inside [`Tape::record`].
pub struct Recorder<const L: usize> {
    id: u32,
    /// Not `Send`: inputs are registered on the recording thread.
    _thread: PhantomData<*const ()>,
}

impl<const L: usize> Recorder<L> {
    /// Registers an input with its value and lanes (the tangent directions).
    pub fn variable(&self, value: Dual<L>) -> Taped<L> {
        on_active(
            |id| id == self.id,
            |r: &mut Recording<L>, id| {
                // its own operand with φ_a = 1: the sweep, which clears every
                // adjoint it has passed on, leaves an input's in place
                let index = r.nodes.len() as u32;
                r.push([index, SINK], [1.0, 0.0], [0.0; 3], &value.eps);
                r.inputs.push(index);
                Taped {
                    value,
                    index,
                    recording: id,
                    scale: 1.0,
                }
            },
        )
    }
}

/// Restores the previously active recording when dropped.
struct Activation {
    previous: Active,
}

impl Drop for Activation {
    fn drop(&mut self) {
        ACTIVE.with(|a| a.set(self.previous));
    }
}

/// A tape: records evaluations in [`Taped<L>`] and sweeps them in reverse
/// (module header). Its memory is kept from one recording to the next.
pub struct Tape<const L: usize> {
    recording: Recording<L>,
    /// One per node after a sweep; zero but at the inputs and the sink
    /// between sweeps (the sweep clears what it has passed on), so a sweep
    /// needs no clearing pass over the nodes.
    adjoints: Vec<Adjoints<L, 1>>,
    /// Whether `adjoints` holds a sweep of the current recording.
    swept: bool,
    /// Whether a sweep was left unfinished (a panic): `adjoints` must be cleared.
    dirty: bool,
    /// Each node's new index in [`Tape::retain_reaching`], its memory kept.
    moved: Vec<u32>,
    /// How often each node is used, the operands and partials of the
    /// folded ones and the terms being gathered, in [`Tape::compact`],
    /// their memory kept.
    uses: Vec<u32>,
    folded: Vec<([u32; 2], [f64; 2])>,
    stack: Vec<(u32, f64)>,
}

impl<const L: usize> Default for Tape<L> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const L: usize> Tape<L> {
    pub fn new() -> Self {
        Tape {
            recording: Recording {
                nodes: Vec::new(),
                second: Vec::new(),
                inputs: Vec::new(),
                extra: ExtraTerms::default(),
                id: 0,
            },
            adjoints: Vec::new(),
            swept: false,
            dirty: false,
            moved: Vec::new(),
            uses: Vec::new(),
            folded: Vec::new(),
            stack: Vec::new(),
        }
    }

    /// Clears the tape and records the evaluation `f` runs: inputs come from
    /// [`Recorder::variable`], every operation on them is recorded, and the
    /// values `f` returns can seed [`Tape::reverse`] afterwards. Values of an
    /// earlier recording are invalid from here on.
    pub fn record<R>(&mut self, f: impl FnOnce(&Recorder<L>) -> R) -> R {
        self.clear_adjoints();
        let r = &mut self.recording;
        r.nodes.clear();
        r.second.clear();
        r.inputs.clear();
        r.extra.clear();
        r.id = next_recording();
        r.push([SINK; 2], [0.0; 2], [0.0; 3], &[0.0; L]);
        self.swept = false;
        let id = r.id;
        let active = Active {
            recording: r as *mut Recording<L> as *mut (),
            lanes: L,
            id,
        };
        let _restore = Activation {
            previous: ACTIVE.with(|a| a.replace(active)),
        };
        f(&Recorder {
            id,
            _thread: PhantomData,
        })
    }

    /// Drops every operation of the last recording that no value of
    /// `outputs` depends on (what the program computed besides them),
    /// keeping the inputs and the order of the rest, and moves `outputs`
    /// to the shorter recording. Every later sweep seeded on `outputs`
    /// gives what it gave before, bit for bit (the zeros a dead operation
    /// passed on, a sign of zero aside), and visits only the operations
    /// that reach them. The shorter recording is a new one: any other value
    /// of the old one is invalid from here on, a panic if given to a sweep.
    pub fn retain_reaching(&mut self, outputs: &mut [Taped<L>]) {
        self.compact(outputs, false);
    }

    /// [`Tape::retain_reaching`], and every sum folded into the sum it is
    /// a term of: a linear operation (no second partials; not an input,
    /// not one of `outputs`) that is the operand of exactly one operation,
    /// itself linear, is dropped, and its terms become that operation's,
    /// their partials multiplied by its own. A chain of sums (Σ_k t_k
    /// recorded two operands at a time, a modal projection, a quadrature)
    /// becomes one node of many terms, so a replay writes and a sweep reads
    /// no lanes and no adjoints of the partial sums: 44 % of the nodes that
    /// reach the residual of the 40-element BO-105. The sweeps give what
    /// they gave before to rounding: a folded term's partial is a product
    /// of partials, and a sum runs over its terms in the order the operands
    /// were nested (the same numbers where the partials are ±1 and the
    /// chain grew on its first operand, as `Σ` does).
    pub fn retain_reaching_and_fold(&mut self, outputs: &mut [Taped<L>]) {
        self.compact(outputs, true);
    }

    /// [`Tape::retain_reaching`], the sums folded when `fold`
    /// ([`Tape::retain_reaching_and_fold`]): one pass from the last node
    /// to the first (what is live, how often and by what each node is
    /// used: all its users come after it), then one in order that moves
    /// the kept nodes down in place.
    fn compact(&mut self, outputs: &mut [Taped<L>], fold: bool) {
        self.clear_adjoints();
        self.swept = false;
        let r = &mut self.recording;
        assert!(
            r.extra.ends.is_empty(),
            "a recording whose sums are folded is not compacted again"
        );
        for x in outputs.iter() {
            assert!(
                x.recording == 0 || x.recording == r.id,
                "a taped value of another recording given to this tape"
            );
        }
        // per node, until it is moved: how many live operations use it, and
        // whether one of them has second partials (BY_NONLINEAR); the sink,
        // the inputs and the outputs are PINNED (live, never folded)
        const BY_NONLINEAR: u32 = 1 << 31;
        const PINNED: u32 = 1 << 30;
        let n = r.nodes.len();
        let is_input = |i: usize, node: &Node| node.operands[0] as usize == i;
        let is_linear = |node: &Node| node.curvature == [0.0; 3];
        let uses = &mut self.uses;
        uses.clear();
        uses.resize(n, 0);
        uses[SINK as usize] = PINNED;
        for &i in &r.inputs {
            uses[i as usize] = PINNED;
        }
        for x in outputs.iter().filter(|x| x.recording != 0) {
            uses[x.index as usize] |= PINNED;
        }
        // then what becomes of each: DEAD, FOLDED (into its one user) or kept
        // (in the pass in order, a folded node's becomes FOLDED_TERMS and
        // its place in `folded`, a kept one's its new index)
        const DEAD: u32 = u32::MAX;
        const FOLDED: u32 = u32::MAX - 1;
        const KEPT: u32 = 0;
        const FOLDED_TERMS: u32 = 1 << 31;
        assert!(n < FOLDED_TERMS as usize, "tape longer than 2³¹ nodes");
        let moved = &mut self.moved;
        moved.clear();
        moved.resize(n, DEAD);
        for i in (1..n).rev() {
            let node = &r.nodes[i];
            let u = uses[i];
            if u == 0 {
                continue; // reaches no output
            }
            let linear = is_linear(node);
            moved[i] = if fold && u == 1 && linear {
                FOLDED // used once, by a linear operation, not pinned
            } else {
                KEPT
            };
            if !is_input(i, node) {
                for o in node.operands {
                    let o = &mut uses[o as usize];
                    *o += 1;
                    if !linear {
                        *o |= BY_NONLINEAR;
                    }
                }
            }
        }
        moved[SINK as usize] = KEPT;
        // in order: a kept node's operands are moved before it, a folded
        // one's terms wait in `folded` (by their index there) for its user
        let (folded, stack, extra) = (&mut self.folded, &mut self.stack, &mut r.extra);
        folded.clear();
        if fold {
            extra.ends.push(0);
        }
        let mut k = 0;
        for i in 0..n {
            let node = r.nodes[i];
            match moved[i] {
                DEAD => continue,
                FOLDED => {
                    moved[i] = FOLDED_TERMS | folded.len() as u32;
                    folded.push((node.operands, node.partials));
                    continue;
                }
                _ => {}
            }
            moved[i] = k as u32;
            let mut kept = node;
            if i == SINK as usize || is_input(i, &node) {
                kept.operands = [k as u32, SINK];
            } else if !fold || !is_linear(&node) {
                kept.operands = node.operands.map(|o| moved[o as usize]);
            } else {
                // the terms depth first, first operand first
                let mut terms = [(SINK, 0.0); 2];
                let mut count = 0;
                stack.clear();
                stack.push((node.operands[1], node.partials[1]));
                stack.push((node.operands[0], node.partials[0]));
                while let Some((o, f)) = stack.pop() {
                    if o == SINK {
                        continue; // a constant: no term
                    }
                    // a live node's operands are live: folded or moved
                    let m = moved[o as usize];
                    if m & FOLDED_TERMS != 0 {
                        let ([a, b], [fa, fb]) = folded[(m & !FOLDED_TERMS) as usize];
                        stack.push((b, f * fb));
                        stack.push((a, f * fa));
                    } else if count < 2 {
                        terms[count] = (m, f);
                        count += 1;
                    } else {
                        extra.terms.push((m, f));
                    }
                }
                kept.operands = [terms[0].0, terms[1].0];
                kept.partials = [terms[0].1, terms[1].1];
            }
            r.nodes[k] = kept;
            if L > 0 {
                r.second[k] = r.second[i];
            }
            if fold {
                extra.ends.push(extra.terms.len() as u32);
            }
            k += 1;
        }
        r.nodes.truncate(k);
        r.second.truncate(k);
        for i in &mut r.inputs {
            *i = moved[*i as usize];
        }
        r.id = next_recording();
        for x in outputs.iter_mut().filter(|x| x.recording != 0) {
            x.index = moved[x.index as usize];
            x.recording = r.id;
        }
    }

    /// Operations and inputs recorded in the last recording.
    pub fn len(&self) -> usize {
        self.recording.nodes.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// One reverse sweep of the last recording, seeded with `seeds` (a
    /// constant's seed is ignored; a value seeded twice gets both). Replaces
    /// the adjoints of an earlier sweep.
    pub fn reverse(&mut self, seeds: &[(Taped<L>, Adjoint<L>)]) {
        for (x, _) in seeds {
            assert!(
                x.recording == 0 || x.recording == self.recording.id,
                "a taped value of another recording given to this tape"
            );
        }
        self.clear_adjoints();
        self.adjoints
            .resize(self.recording.nodes.len(), Adjoints::default());
        self.dirty = true;
        for (x, seed) in seeds {
            if x.recording == 0 {
                continue;
            }
            let a = &mut self.adjoints[x.index as usize];
            a.value[0] += seed.value * x.scale;
            for l in 0..L {
                a.lanes[0][l] += seed.lanes[l] * x.scale;
            }
        }
        sweep_seeds(
            &self.recording.nodes,
            &self.recording.extra,
            &self.recording.second,
            &mut self.adjoints,
            &(),
        );
        self.dirty = false;
        self.swept = true;
    }

    /// Makes every adjoint zero: the inputs' and the sink's after a sweep,
    /// all of them after an unfinished one.
    fn clear_adjoints(&mut self) {
        if self.dirty {
            self.adjoints.fill(Adjoints::default());
            self.dirty = false;
        } else {
            for &i in self.recording.inputs.iter().chain(&[SINK]) {
                if let Some(a) = self.adjoints.get_mut(i as usize) {
                    *a = Adjoints::default();
                }
            }
        }
    }

    /// The adjoints of the inputs after [`Tape::reverse`], in the order they
    /// were registered.
    pub fn input_adjoints(&self) -> impl ExactSizeIterator<Item = Adjoint<L>> + '_ {
        assert!(self.swept, "no reverse sweep of this recording yet");
        self.recording.inputs.iter().map(|&i| {
            let a = &self.adjoints[i as usize];
            Adjoint {
                value: a.value[0],
                lanes: a.lanes[0],
            }
        })
    }
}

/// Σ_l a_l b_l.
#[inline(always)]
fn lane_dot<const L: usize>(a: &[f64; L], b: &[f64; L]) -> f64 {
    let mut s = 0.0;
    for l in 0..L {
        s += a[l] * b[l];
    }
    s
}

/// The adjoint of one node in a second-order sweep of G seeds at once
/// (one replay of the lanes, G gradients): per seed its value part and its
/// L lanes.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct Adjoints<const L: usize, const G: usize> {
    value: [f64; G],
    lanes: [[f64; L]; G],
}

impl<const L: usize, const G: usize> Default for Adjoints<L, G> {
    fn default() -> Self {
        Adjoints {
            value: [0.0; G],
            lanes: [[0.0; L]; G],
        }
    }
}

/// The reverse sweep (module header) of `nodes` whose lanes are `lanes`
/// (one per node, empty when L = 0), for the seeds the adjoints `A` carry
/// at once (G real ones, [`Adjoints`], or one complex one,
/// [`ComplexAdjoints`]: one pass over the nodes and their lanes, the memory
/// traffic the sweep is bound by, for all of them): every node's adjoint to its operands, last node first,
/// leaving it zero (an input, its own operand, gets its adjoint back; the
/// sink's collects what constants would get and is never read).
///
/// Kept out of line (as is [`Tape::replay_lanes`]): with the crate in one
/// codegen unit it was inlined into its callers, and their sweeps of a
/// functional at 40 elements measured 284-311 ms against 162-173 ms in the
/// runs beside them; out of line, the hot loop is the same code wherever it
/// is called from.
#[inline(never)]
fn sweep_seeds<const L: usize, A: SweepAdjoint<L>>(
    nodes: &[Node],
    extra: &ExtraTerms,
    lanes: &[[f64; L]],
    adj: &mut [A],
    layout: &A::Layout,
) {
    for i in (1..nodes.len()).rev() {
        let Node {
            operands: [a, b],
            partials: [fa, fb],
            curvature: [caa, cab, cbb],
        } = nodes[i];
        let (a, b) = (a as usize, b as usize);
        if i >= PREFETCH_AHEAD {
            let ahead = &nodes[i - PREFETCH_AHEAD];
            let [pa, pb] = ahead.operands;
            // a linear operation reads no lanes (below)
            if L > 0 && ahead.curvature != [0.0; 3] {
                prefetch(&lanes[pa as usize]);
                prefetch(&lanes[pb as usize]);
            }
            prefetch(&adj[pa as usize]);
            prefetch(&adj[pb as usize]);
            for &(o, _) in extra.of(i - PREFETCH_AHEAD) {
                prefetch(&adj[o as usize]);
            }
        }
        let zbar = std::mem::take(&mut adj[i]);
        // a folded sum's terms beyond its two (none but on a sum)
        for &(o, f) in extra.of(i) {
            zbar.pass_linear(&mut adj[o as usize], f);
        }
        if L > 0 && caa == 0.0 && cab == 0.0 && cbb == 0.0 {
            // linear in its operands (a sum, a difference, an input): no
            // second derivatives, so the operands' lanes are not read (a
            // first-order sweep, L = 0, reads none and takes no branch)
            zbar.pass_linear(&mut adj[a], fa);
            if fb != 0.0 {
                zbar.pass_linear(&mut adj[b], fb);
            }
            continue;
        }
        // no lanes are stored without lanes (a first-order recording)
        let none = [0.0; L];
        let (la, lb) = if L == 0 {
            (&none, &none)
        } else {
            (&lanes[a], &lanes[b])
        };
        let (ta, tb) = zbar.dots(layout, la, lb);
        zbar.pass(&mut adj[a], fa, caa, ta, cab, tb);
        if fb != 0.0 || cab != 0.0 || cbb != 0.0 {
            zbar.pass(&mut adj[b], fb, cab, ta, cbb, tb);
        }
    }
}

/// A node's adjoint in a sweep ([`sweep_seeds`]): its value parts and
/// tangent adjoints, and what it passes to an operand.
trait SweepAdjoint<const L: usize>: Default {
    /// The contractions of the tangent adjoints with the operands' lanes,
    /// one per value part.
    type Dots: Copy;
    /// Which lanes each value part contracts, when a sweep says so at run
    /// time ([`BlockAdjoints`]; `()` otherwise).
    type Layout;
    fn dots(&self, layout: &Self::Layout, la: &[f64; L], lb: &[f64; L])
    -> (Self::Dots, Self::Dots);
    /// To the operand's adjoint x: x += f z̄ (value parts and tangent
    /// adjoints) + c₁ t₁ + c₂ t₂ (value parts), with f its first partial and
    /// c₁, c₂ the second partials that meet the contractions t₁, t₂.
    fn pass(&self, x: &mut Self, f: f64, c1: f64, t1: Self::Dots, c2: f64, t2: Self::Dots);
    /// [`Self::pass`] of an operation without second derivatives (c₁ = c₂
    /// = 0): x += f z̄, the same numbers (a sign of zero aside) without the
    /// contractions.
    fn pass_linear(&self, x: &mut Self, f: f64);
}

impl<const L: usize, const G: usize> SweepAdjoint<L> for Adjoints<L, G> {
    type Dots = [f64; G];
    type Layout = ();
    #[inline(always)]
    fn dots(&self, _: &(), la: &[f64; L], lb: &[f64; L]) -> ([f64; G], [f64; G]) {
        // both operands' sums side by side: two independent chains
        let (mut ta, mut tb) = ([0.0; G], [0.0; G]);
        for g in 0..G {
            ta[g] = lane_dot(&self.lanes[g], la);
            tb[g] = lane_dot(&self.lanes[g], lb);
        }
        (ta, tb)
    }
    #[inline(always)]
    fn pass(&self, x: &mut Self, f: f64, c1: f64, t1: [f64; G], c2: f64, t2: [f64; G]) {
        for g in 0..G {
            x.value[g] += f * self.value[g] + c1 * t1[g] + c2 * t2[g];
            for l in 0..L {
                x.lanes[g][l] += f * self.lanes[g][l];
            }
        }
    }
    #[inline(always)]
    fn pass_linear(&self, x: &mut Self, f: f64) {
        for g in 0..G {
            x.value[g] += f * self.value[g];
            for l in 0..L {
                x.lanes[g][l] += f * self.lanes[g][l];
            }
        }
    }
}

/// The value-part adjoints of the `inputs` (one list per seed, `value` of
/// each node's adjoint) moved out of `adj` into `out`, and the sink's
/// cleared: a sweep leaves every other adjoint zero.
fn take_inputs<A: Default, V: IntoIterator<Item = f64>>(
    inputs: &[u32],
    adj: &mut [A],
    value: impl Fn(&A) -> V,
    out: &mut [Vec<f64>],
) {
    for o in out.iter_mut() {
        o.clear();
    }
    for &i in inputs {
        let v = value(&std::mem::take(&mut adj[i as usize]));
        for (o, v) in out.iter_mut().zip(v) {
            o.push(v);
        }
    }
    adj[SINK as usize] = A::default();
}

/// How many nodes ahead of a sweep their operands' lanes and adjoints are
/// fetched into the cache. A node's operands are often far back on the tape
/// (a state or a frame quantity read by every section), and a sweep that
/// waits for each in turn is bound by the memory's latency, not by its
/// arithmetic; fetched ahead, the reads overlap.
const PREFETCH_AHEAD: usize = 16;

/// A hint to bring `x` (every cache line of it) into the cache.
#[inline(always)]
fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        let p = x as *const T as *const i8;
        for k in 0..std::mem::size_of::<T>().div_ceil(64) {
            // SAFETY: a prefetch is a hint: it never faults and changes no
            // value. Every address is within the live `&T`.
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                    p.wrapping_add(64 * k),
                )
            };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// The memory of a replay and its sweeps, whatever their lane count: every
/// node's lanes and adjoints as plain numbers, which a work of L lanes
/// ([`SecondOrderWork`], [`ComplexSecondOrderWork`]) views as its own
/// types. One scratch so serves every lane count in turn: kept per thread
/// ([`with_lane_scratch`]), it is as large as the largest replay it served,
/// where a scratch per lane count kept the sum of them. A sweep leaves its
/// adjoints zero (every node it visits, the sink and the inputs taken), so
/// a view of another lane count starts from zeros too.
#[derive(Default)]
pub struct LaneScratch {
    lanes: Vec<f64>,
    adjoints: Vec<f64>,
}

/// Values made of f64s alone, so that a buffer of f64s may be viewed as a
/// slice of them ([`view`]).
///
/// # Safety
/// An implementor's size is a multiple of that of f64, its alignment at
/// most f64's, it has no padding, and every bit pattern of its f64s is a
/// valid value: an array of f64s, or a `#[repr(C)]` struct of such arrays.
unsafe trait F64s: Copy {}
// SAFETY: an array of f64s.
unsafe impl<const L: usize> F64s for [f64; L] {}
// SAFETY: `#[repr(C)]`, fields arrays of f64s only.
unsafe impl<const L: usize, const G: usize> F64s for Adjoints<L, G> {}
// SAFETY: `#[repr(C)]`, fields arrays of f64s only.
unsafe impl<const L: usize, const P: usize> F64s for ComplexAdjoints<L, P> {}

/// The first `len` values of T held in `buf`, which grows with zeros to
/// hold them (its numbers beyond are kept).
fn view<T: F64s>(buf: &mut Vec<f64>, len: usize) -> &mut [T] {
    let per = std::mem::size_of::<T>() / std::mem::size_of::<f64>();
    if buf.len() < len * per {
        buf.resize(len * per, 0.0);
    }
    // SAFETY: T is `per` f64s with at most f64's alignment and any bit
    // pattern valid (F64s); `buf` holds at least len·per initialized f64s,
    // borrowed mutably for the slice's life. A zero-sized T (no lanes) makes
    // a slice of `len` ZSTs at the buffer's aligned, non-null pointer.
    unsafe { std::slice::from_raw_parts_mut(buf.as_mut_ptr().cast::<T>(), len) }
}

impl LaneScratch {
    /// The lanes (L per node) and adjoints (of type A) of `nodes` nodes.
    fn views<const L: usize, A: F64s>(&mut self, nodes: usize) -> (&mut [[f64; L]], &mut [A]) {
        (
            view(&mut self.lanes, nodes),
            view(&mut self.adjoints, nodes),
        )
    }
}

/// A work that views a [`LaneScratch`] ([`with_lane_scratch`]).
pub trait LaneWork: Sized {
    /// The work on `scratch` (its numbers are the work's scratch).
    fn from_scratch(scratch: LaneScratch) -> Self;
    /// The scratch back, for a work of another lane count.
    fn into_scratch(self) -> LaneScratch;
}

/// `f` on a work of this thread's kept [`LaneScratch`] (kept again after;
/// `ad::kept`): every lane count shares the thread's scratch.
pub fn with_lane_scratch<W: LaneWork, R>(f: impl FnOnce(&mut W) -> R) -> R {
    let mut work = W::from_scratch(super::kept::take::<LaneScratch>());
    let out = f(&mut work);
    super::kept::keep(work.into_scratch());
    out
}

/// Scratch of [`Tape::second_order`] with L lanes and G seeds per sweep:
/// every node's lanes and adjoint. Kept from one call to the next, it
/// allocates nothing in steady state.
pub struct SecondOrderWork<const L: usize, const G: usize = 1> {
    scratch: LaneScratch,
    /// Nodes of the recording last replayed (0: none).
    replayed: usize,
    inputs: [Vec<f64>; G],
}

impl<const L: usize, const G: usize> Default for SecondOrderWork<L, G> {
    fn default() -> Self {
        Self::from_scratch(LaneScratch::default())
    }
}

impl<const L: usize, const G: usize> LaneWork for SecondOrderWork<L, G> {
    fn from_scratch(scratch: LaneScratch) -> Self {
        SecondOrderWork {
            scratch,
            replayed: 0,
            inputs: std::array::from_fn(|_| Vec::new()),
        }
    }

    fn into_scratch(self) -> LaneScratch {
        self.scratch
    }
}

impl<const L: usize, const G: usize> SecondOrderWork<L, G> {
    /// The value-part adjoints of the inputs for seed `g` after
    /// [`Tape::second_order_sweep`], in the order they were registered.
    pub fn input_adjoints(&self, g: usize) -> &[f64] {
        &self.inputs[g]
    }
}

impl Tape<0> {
    /// `adj`, one per node of this recording (zero: every sweep leaves it
    /// so, no clearing pass), with `seeds` added by `add(adjoint, seed, k)`
    /// at their nodes, k the value's scale on its node; a constant's seed is
    /// ignored, a value seeded twice gets both.
    fn seeded<A: Default + Clone, S>(
        &self,
        seeds: &[(Taped<0>, S)],
        adj: &mut [A],
        add: impl Fn(&mut A, &S, f64),
    ) {
        self.assert_own(seeds.iter().map(|(x, _)| x));
        assert_eq!(adj.len(), self.recording.nodes.len());
        for (x, seed) in seeds.iter().filter(|(x, _)| x.recording != 0) {
            add(&mut adj[x.index as usize], seed, x.scale);
        }
    }

    /// Panics unless every seeded value is a constant or of this recording.
    fn assert_own<'s>(&self, seeds: impl IntoIterator<Item = &'s Taped<0>>) {
        for x in seeds {
            assert!(
                x.recording == 0 || x.recording == self.recording.id,
                "a taped value of another recording given to this tape"
            );
        }
    }

    /// The lanes of a recording made without them (`Taped<0>`), replayed:
    /// ż = φ_a ȧ + φ_b ḃ at every node from the inputs' lanes `input_lanes`
    /// (one per input, in the order they were registered), into `work`. The
    /// same numbers as recording with those lanes to rounding, without
    /// evaluating the program again: a second-order adjoint of many seeds
    /// and directions costs one recording and, per direction set, this pass
    /// and [`Tape::second_order_sweep`].
    pub fn second_order<const L: usize, const G: usize>(
        &self,
        input_lanes: &[[f64; L]],
        work: &mut SecondOrderWork<L, G>,
    ) {
        let nodes = self.recording.nodes.len();
        self.replay_lanes(
            input_lanes,
            work.scratch.views::<L, Adjoints<L, G>>(nodes).0,
        );
        work.replayed = nodes;
    }

    /// The lanes of every node from the inputs' `input_lanes` into `lanes`
    /// ([`Tape::second_order`]).
    #[inline(never)]
    fn replay_lanes<const L: usize>(&self, input_lanes: &[[f64; L]], lanes: &mut [[f64; L]]) {
        let r = &self.recording;
        assert_eq!(
            input_lanes.len(),
            r.inputs.len(),
            "one set of lanes per input of the recording"
        );
        // every node's lanes are written below (the sink's are zero), and
        // every sweep leaves the adjoints zero: no clearing pass over them
        assert_eq!(lanes.len(), r.nodes.len());
        lanes[SINK as usize] = [0.0; L];
        for (&i, l) in r.inputs.iter().zip(input_lanes) {
            lanes[i as usize] = *l;
        }
        for i in 1..r.nodes.len() {
            let Node {
                operands: [a, b],
                partials: [fa, fb],
                ..
            } = r.nodes[i];
            if let Some(ahead) = r.nodes.get(i + PREFETCH_AHEAD) {
                prefetch(&lanes[ahead.operands[0] as usize]);
                prefetch(&lanes[ahead.operands[1] as usize]);
                for &(o, _) in r.extra.of(i + PREFETCH_AHEAD) {
                    prefetch(&lanes[o as usize]);
                }
            }
            if a as usize == i {
                continue; // an input: its lanes are given
            }
            let (la, lb) = (&lanes[a as usize], &lanes[b as usize]);
            let mut z = [0.0; L];
            for l in 0..L {
                z[l] = fa * la[l] + fb * lb[l];
            }
            // a folded sum's terms beyond its two, in their order
            for &(o, f) in r.extra.of(i) {
                let lo = &lanes[o as usize];
                for l in 0..L {
                    z[l] += f * lo[l];
                }
            }
            lanes[i] = z;
        }
    }

    /// One second-order reverse sweep of the lanes [`Tape::second_order`]
    /// replayed into `work`, for G seeds at once: `seeds` holds, per value
    /// of this recording, its lane seeds ω_l for each of the G (a
    /// constant's seed is ignored). The value-part adjoints at the inputs,
    /// ∇_z Σ_l ω_lᵀ J δ_l for each seed, are then
    /// [`SecondOrderWork::input_adjoints`]. Several sweeps may follow one
    /// replay.
    pub fn second_order_sweep<const L: usize, const G: usize>(
        &self,
        seeds: &[(Taped<0>, [[f64; L]; G])],
        work: &mut SecondOrderWork<L, G>,
    ) {
        let r = &self.recording;
        assert_eq!(
            work.replayed,
            r.nodes.len(),
            "second_order must replay this recording first"
        );
        let (lanes, adj) = work.scratch.views::<L, Adjoints<L, G>>(r.nodes.len());
        self.seeded(seeds, adj, |a, seed, k| {
            for g in 0..G {
                for l in 0..L {
                    a.lanes[g][l] += seed[g][l] * k;
                }
            }
        });
        sweep_seeds(&r.nodes, &r.extra, lanes, adj, &());
        take_inputs(&r.inputs, adj, |a| a.value, &mut work.inputs);
    }

    /// A first-order reverse sweep of G seeds at once: `seeds` holds, per
    /// value of this recording, its G adjoints (a constant's seed is
    /// ignored; a value seeded twice gets both). The gradients at the
    /// inputs, one per seed, are then [`SecondOrderWork::input_adjoints`].
    /// One pass over the nodes for G gradients; the recording is kept for
    /// further sweeps.
    pub fn gradients<const G: usize>(
        &self,
        seeds: &[(Taped<0>, [f64; G])],
        work: &mut SecondOrderWork<0, G>,
    ) {
        let r = &self.recording;
        let adj = view::<Adjoints<0, G>>(&mut work.scratch.adjoints, r.nodes.len());
        self.seeded(seeds, adj, |a, seed, k| {
            for g in 0..G {
                a.value[g] += seed[g] * k;
            }
        });
        sweep_seeds(&r.nodes, &r.extra, &[], adj, &());
        take_inputs(&r.inputs, adj, |a| a.value, &mut work.inputs);
    }

    /// A second-order adjoint of one complex bilinear output
    /// s = Σ_m ŵ_mᵀ J δ_m (complex ŵ_m, δ_m, no conjugate; a pole's pass,
    /// `sensitivity::adjoint`), its real and imaginary parts at once: the
    /// lanes of the L/2 directions δ_m replayed from `input_lanes` (lane 2m
    /// the real part of δ_m, 2m + 1 the imaginary), then one sweep from
    /// `seeds`, per value of this recording its ŵ_m the same way. The same
    /// numbers as [`Tape::second_order_sweep`] with the two real seeds of
    /// Re s and Im s ((Re ŵ, −Im ŵ) and (Im ŵ, Re ŵ) on each member's two
    /// lanes), bit for bit: the tangent adjoints of those two seeds are each
    /// other's up to sign and order, so one set of them is carried, L
    /// numbers and a complex value per node instead of 2L + 2. The
    /// value-part adjoints at the inputs, ∇ Re s and ∇ Im s, are then
    /// [`ComplexSecondOrderWork::input_adjoints`].
    ///
    /// P outputs share one replay and one sweep: output p's lanes and seeds
    /// are the p-th L/P of each, and each output's numbers are bit for bit
    /// those of its own sweep (its sums run over its own lanes in the same
    /// order); the operands' lanes and adjoints the sweep waits for are then
    /// fetched once for all P.
    pub fn complex_second_order<const L: usize, const P: usize>(
        &self,
        input_lanes: &[[f64; L]],
        seeds: &[(Taped<0>, [f64; L])],
        work: &mut ComplexSecondOrderWork<L, P>,
    ) {
        const {
            assert!(
                P > 0 && L.is_multiple_of(2 * P),
                "complex lanes come in pairs, the same number per output"
            )
        };
        let r = &self.recording;
        let (lanes, adj) = work
            .scratch
            .views::<L, ComplexAdjoints<L, P>>(r.nodes.len());
        self.replay_lanes(input_lanes, lanes);
        self.seeded(seeds, adj, |a, seed, k| {
            for l in 0..L {
                a.lanes[l] += seed[l] * k;
            }
        });
        sweep_seeds(&r.nodes, &r.extra, lanes, adj, &());
        take_inputs(
            &r.inputs,
            adj,
            |a| a.value.into_iter().flatten(),
            &mut work.inputs,
        );
    }
}

/// The adjoint of one node in a complex second-order sweep
/// ([`Tape::complex_second_order`]) of P outputs: each one's complex value
/// part and its L/(2P) complex tangent adjoints (lane 2m real, 2m + 1
/// imaginary, output p's from lane p·L/P on).
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct ComplexAdjoints<const L: usize, const P: usize> {
    value: [[f64; 2]; P],
    lanes: [f64; L],
}

impl<const L: usize, const P: usize> Default for ComplexAdjoints<L, P> {
    fn default() -> Self {
        ComplexAdjoints {
            value: [[0.0; 2]; P],
            lanes: [0.0; L],
        }
    }
}

/// Σ_m λ_m ȧ_m of the complex lanes (pairs) `first..first + count` (one
/// output's), its real and imaginary parts summed in the order of
/// [`lane_dot`] over the real seeds (Re ŵ, −Im ŵ) and (Im ŵ, Re ŵ), so
/// that the sums are that sweep's bit for bit.
#[inline(always)]
fn complex_lane_dot<const L: usize>(
    lambda: &[f64; L],
    a: &[f64; L],
    first: usize,
    count: usize,
) -> [f64; 2] {
    let (mut re, mut im) = (0.0, 0.0);
    for m in 0..count / 2 {
        let k = first + 2 * m;
        let (lr, li) = (lambda[k], lambda[k + 1]);
        let (ar, ai) = (a[k], a[k + 1]);
        re += lr * ar;
        re += -li * ai;
        im += li * ar;
        im += lr * ai;
    }
    [re, im]
}

/// P complex seeds ([`Tape::complex_second_order`]): the contractions
/// are complex products of each output's own lanes.
impl<const L: usize, const P: usize> SweepAdjoint<L> for ComplexAdjoints<L, P> {
    type Dots = [[f64; 2]; P];
    type Layout = ();
    #[inline(always)]
    fn dots(&self, _: &(), la: &[f64; L], lb: &[f64; L]) -> (Self::Dots, Self::Dots) {
        let per = L / P;
        (
            std::array::from_fn(|p| complex_lane_dot(&self.lanes, la, p * per, per)),
            std::array::from_fn(|p| complex_lane_dot(&self.lanes, lb, p * per, per)),
        )
    }
    #[inline(always)]
    fn pass(&self, x: &mut Self, f: f64, c1: f64, t1: Self::Dots, c2: f64, t2: Self::Dots) {
        for p in 0..P {
            for g in 0..2 {
                x.value[p][g] += f * self.value[p][g] + c1 * t1[p][g] + c2 * t2[p][g];
            }
        }
        for l in 0..L {
            x.lanes[l] += f * self.lanes[l];
        }
    }
    #[inline(always)]
    fn pass_linear(&self, x: &mut Self, f: f64) {
        for p in 0..P {
            for g in 0..2 {
                x.value[p][g] += f * self.value[p][g];
            }
        }
        for l in 0..L {
            x.lanes[l] += f * self.lanes[l];
        }
    }
}

/// Scratch of [`Tape::complex_second_order`] for P outputs at once: every
/// node's lanes and complex adjoints. Kept from one call to the next, it
/// allocates nothing in steady state.
pub struct ComplexSecondOrderWork<const L: usize, const P: usize = 1> {
    scratch: LaneScratch,
    /// Per output its Re and Im parts: list 2p + part.
    inputs: Vec<Vec<f64>>,
}

impl<const L: usize, const P: usize> Default for ComplexSecondOrderWork<L, P> {
    fn default() -> Self {
        Self::from_scratch(LaneScratch::default())
    }
}

impl<const L: usize, const P: usize> LaneWork for ComplexSecondOrderWork<L, P> {
    fn from_scratch(scratch: LaneScratch) -> Self {
        ComplexSecondOrderWork {
            scratch,
            inputs: vec![Vec::new(); 2 * P],
        }
    }

    fn into_scratch(self) -> LaneScratch {
        self.scratch
    }
}

impl<const L: usize, const P: usize> ComplexSecondOrderWork<L, P> {
    /// The value-part adjoints of the inputs after
    /// [`Tape::complex_second_order`], in the order they were registered:
    /// part 0 of Re s, part 1 of Im s (of the first output).
    pub fn input_adjoints(&self, part: usize) -> &[f64] {
        self.input_adjoints_of(0, part)
    }

    /// [`Self::input_adjoints`] of output `p` of the P.
    pub fn input_adjoints_of(&self, p: usize, part: usize) -> &[f64] {
        &self.inputs[2 * p + part]
    }
}

/// The most seeds of one blocked sweep ([`Tape::block_second_order`]).
pub const MAX_BLOCKS: usize = 4;

/// The adjoint of one node in a blocked second-order sweep
/// ([`Tape::block_second_order`]) of B real seeds on disjoint blocks of the
/// L lanes: each seed's value part, and the tangent adjoints of every lane
/// (a lane's seed is its block's, so each carries one seed's alone).
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct BlockAdjoints<const L: usize, const B: usize> {
    value: [f64; B],
    lanes: [f64; L],
}

impl<const L: usize, const B: usize> Default for BlockAdjoints<L, B> {
    fn default() -> Self {
        BlockAdjoints {
            value: [0.0; B],
            lanes: [0.0; L],
        }
    }
}

// SAFETY: `#[repr(C)]`, fields arrays of f64s only.
unsafe impl<const L: usize, const B: usize> F64s for BlockAdjoints<L, B> {}

/// B real seeds, each on its own block of lanes (start..end, in the
/// [`Tape::block_second_order`] layout): a value part contracts its own
/// block's lanes only, in the order of [`lane_dot`].
impl<const L: usize, const B: usize> SweepAdjoint<L> for BlockAdjoints<L, B> {
    type Dots = [f64; B];
    type Layout = [(usize, usize); B];
    #[inline(always)]
    fn dots(&self, layout: &Self::Layout, la: &[f64; L], lb: &[f64; L]) -> ([f64; B], [f64; B]) {
        let (mut ta, mut tb) = ([0.0; B], [0.0; B]);
        for (g, &(start, end)) in layout.iter().enumerate() {
            let (z, a, b) = (&self.lanes[start..end], &la[start..end], &lb[start..end]);
            for ((z, a), b) in z.iter().zip(a).zip(b) {
                ta[g] += z * a;
                tb[g] += z * b;
            }
        }
        (ta, tb)
    }
    #[inline(always)]
    fn pass(&self, x: &mut Self, f: f64, c1: f64, t1: [f64; B], c2: f64, t2: [f64; B]) {
        for g in 0..B {
            x.value[g] += f * self.value[g] + c1 * t1[g] + c2 * t2[g];
        }
        for l in 0..L {
            x.lanes[l] += f * self.lanes[l];
        }
    }
    #[inline(always)]
    fn pass_linear(&self, x: &mut Self, f: f64) {
        for g in 0..B {
            x.value[g] += f * self.value[g];
        }
        for l in 0..L {
            x.lanes[l] += f * self.lanes[l];
        }
    }
}

impl Tape<0> {
    /// Several second-order adjoints of one seed each in one replay and one
    /// sweep: seed g's directions are the lanes `blocks[g].0..blocks[g].1`
    /// of `input_lanes` (one set per input), and its lane seeds the same
    /// lanes of `seeds` (per value of this recording; a constant's seed is
    /// ignored). Seed g's value-part adjoints at the inputs, ∇_z of
    /// Σ_l ω_lᵀ J δ_l over its lanes, are then
    /// [`SecondOrderWork::input_adjoints`]`(g)`: bit for bit those of
    /// its own [`Tape::second_order`] and [`Tape::second_order_sweep`] with
    /// its lanes alone (a sign of zero aside; the lanes are independent,
    /// and its contractions run over its own lanes in the same order). A
    /// replay and a sweep cost a part that grows with the lanes and one
    /// that does not (reading the nodes, waiting for their operands): the
    /// seeds share the second. Unused blocks are empty ranges.
    pub fn block_second_order<const L: usize, const B: usize>(
        &self,
        input_lanes: &[[f64; L]],
        seeds: &[(Taped<0>, [f64; L])],
        blocks: &[(usize, usize); B],
        work: &mut SecondOrderWork<L, B>,
    ) {
        let mut next = 0;
        for &(start, end) in blocks {
            assert!(
                start <= end && end <= L && (start >= next || start == end),
                "blocks {blocks:?}: disjoint, in order, within the {L} lanes"
            );
            next = next.max(end);
        }
        let r = &self.recording;
        let (lanes, adj) = work.scratch.views::<L, BlockAdjoints<L, B>>(r.nodes.len());
        self.replay_lanes(input_lanes, lanes);
        self.seeded(seeds, adj, |a, seed, k| {
            for l in 0..L {
                a.lanes[l] += seed[l] * k;
            }
        });
        sweep_seeds(&r.nodes, &r.extra, lanes, adj, blocks);
        take_inputs(&r.inputs, adj, |a| a.value, &mut work.inputs);
        // the lanes are this recording's, the adjoints zero again: a plain
        // sweep may follow
        work.replayed = r.nodes.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small functions of (x, y), each built around one operation (or its
    /// forms with a constant operand), with products around it so that
    /// second derivatives flow through it.
    const CASES: [&str; 26] = [
        "add",
        "add_const",
        "sub",
        "mul",
        "div",
        "div_const",
        "neg",
        "assign",
        "f64_ops",
        "sin",
        "cos",
        "sin_cos",
        "tan",
        "sqrt",
        "atan2",
        "atan2_const_x",
        "atan2_const_y",
        "asin",
        "powi",
        "abs",
        "degrees_radians",
        "max_value",
        "clamp_value",
        "sub_from",
        "div_from",
        "constants",
    ];

    fn f<S: Scalar>(case: &str, x: S, y: S) -> S {
        let c = S::constant(0.7);
        let xy = x * y;
        match case {
            "add" => (xy + x * x) * y,
            "add_const" => (c + xy) * (xy + c),
            "sub" => (x * x - xy) * y + (c - xy) * (xy - c),
            "mul" => xy * x + (c * x) * (y * c),
            "div" => (x * x) / (y * y + 1.0) + x / y,
            "div_const" => (xy / c) * x + c / (xy + 2.0),
            "neg" => -xy * x,
            "assign" => {
                let mut a = x;
                a += xy;
                a -= y * y;
                a *= x + y;
                a
            }
            "f64_ops" => ((xy + 1.5) - 0.25) * 3.0 / 7.0 * x,
            "sin" => xy.sin() * x,
            "cos" => xy.cos() * x,
            "sin_cos" => {
                let (s, co) = (xy + x).sin_cos();
                s * co + s * y
            }
            "tan" => xy.tan() * y,
            "sqrt" => (x * x + y * y).sqrt() * x,
            "atan2" => xy.atan2(x + y * y),
            "atan2_const_x" => xy.atan2(c) * y,
            "atan2_const_y" => c.atan2(xy + 1.0) * x,
            "asin" => xy.asin() * x,
            "powi" => {
                xy.powi(3) + (x + y).powi(-2) + x.powi(0) * y + xy.powi(1) * x + (xy * 2.0).powi(2)
            }
            "abs" => xy.abs() * x + (x * x).abs() * y,
            "degrees_radians" => xy.to_degrees() * x + (y * y).to_radians() * x,
            "max_value" => xy.max_value(-1.0) * x + xy.max_value(5.0) * y,
            "clamp_value" => {
                xy.clamp_value(-1.0, 1.0) * x
                    + xy.clamp_value(0.5, 1.0) * y
                    + (x * x).clamp_value(-1.0, 0.1) * y
            }
            "sub_from" => xy.sub_from(2.0) * x,
            "div_from" => xy.div_from(2.0) * x,
            "constants" => (c.sin() * 2.0 + c.sqrt()).div_from(1.0) * xy + c * c,
            _ => unreachable!("{case}"),
        }
    }

    /// Points on either side of the branches (abs, clamp) inside every domain.
    const POINTS: [(f64, f64); 2] = [(0.6, -0.35), (-0.45, 0.8)];

    /// The bits of each number: a comparison that holds only bit for bit.
    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }
    /// The direction of the second-order checks.
    const DIRECTION: [f64; 2] = [0.8, -1.3];

    fn close(a: f64, b: f64, what: &str) {
        assert!(
            (a - b).abs() <= 1e-13 * b.abs().max(1.0),
            "{what}: tape {a:e}, forward {b:e}"
        );
    }

    /// Taped<0>: the gradient by one reverse sweep against forward duals.
    #[test]
    fn gradients_match_forward_duals() {
        let mut tape = Tape::<0>::new();
        for case in CASES {
            for (x0, y0) in POINTS {
                let out = tape.record(|r| {
                    f(
                        case,
                        r.variable(Dual::new(x0, [])),
                        r.variable(Dual::new(y0, [])),
                    )
                });
                tape.reverse(&[(out, Adjoint::value(1.0))]);
                let fwd = f(case, Dual::<2>::variable(x0, 0), Dual::variable(y0, 1));
                assert_eq!(out.value(), fwd.re, "{case}: value");
                for (j, g) in tape.input_adjoints().enumerate() {
                    close(
                        g.value,
                        fwd.eps[j],
                        &format!("{case} at ({x0}, {y0}): ∂/∂z{j}"),
                    );
                }
            }
        }
    }

    /// Two functions of (x, y) on one recording, swept with three seeds at
    /// once (each function alone and a combination): each gradient is its
    /// seeds' combination of the functions' forward-dual gradients.
    #[test]
    fn gradients_of_several_seeds_match_forward_duals() {
        let mut tape = Tape::<0>::new();
        let mut work = SecondOrderWork::<0, 3>::default();
        let seeds = [[1.0, 0.0], [0.0, 1.0], [2.5, -0.75]];
        for (case, other) in CASES.iter().zip(CASES.iter().rev()) {
            for (x0, y0) in POINTS {
                let out = tape.record(|r| {
                    let (x, y) = (r.variable(Dual::new(x0, [])), r.variable(Dual::new(y0, [])));
                    [f(case, x, y), f(other, x, y)]
                });
                let taped: Vec<(Taped<0>, [f64; 3])> = (0..2)
                    .map(|o| (out[o], std::array::from_fn(|g| seeds[g][o])))
                    .collect();
                tape.gradients(&taped, &mut work);
                let fwd =
                    [case, other].map(|c| f(c, Dual::<2>::variable(x0, 0), Dual::variable(y0, 1)));
                for (g, w) in seeds.iter().enumerate() {
                    for j in 0..2 {
                        close(
                            work.input_adjoints(g)[j],
                            w[0] * fwd[0].eps[j] + w[1] * fwd[1].eps[j],
                            &format!("{case}, {other} at ({x0}, {y0}), seed {g}: ∂/∂z{j}"),
                        );
                    }
                }
            }
        }
    }

    /// A complex second-order sweep (two members, four lanes) against the
    /// real sweep of its two seeds, Re s and Im s: bit for bit, on every
    /// case (two outputs, so that seeds meet on shared nodes).
    #[test]
    fn complex_sweep_is_the_real_sweep_of_its_two_parts() {
        let tape = &mut Tape::<0>::new();
        let mut real = SecondOrderWork::<4, 2>::default();
        let mut complex = ComplexSecondOrderWork::<4>::default();
        let lanes = [[0.3, -1.1, 0.7, 0.25], [-0.6, 0.4, 1.3, -0.9]];
        // ŵ_m of each output: (Re, Im) of member 0, then of member 1
        let w = [[0.8, -0.35, -1.2, 0.6], [0.45, 1.05, 0.2, -0.7]];
        for (case, other) in CASES.iter().zip(CASES.iter().rev()) {
            for (x0, y0) in POINTS {
                let out = tape.record(|r| {
                    let (x, y) = (r.variable(Dual::new(x0, [])), r.variable(Dual::new(y0, [])));
                    [f(case, x, y), f(other, x, y)]
                });
                tape.second_order(&lanes, &mut real);
                let seeds: Vec<(Taped<0>, [[f64; 4]; 2])> = (0..2)
                    .map(|o| {
                        let [r0, i0, r1, i1] = w[o];
                        (out[o], [[r0, -i0, r1, -i1], [i0, r0, i1, r1]])
                    })
                    .collect();
                tape.second_order_sweep(&seeds, &mut real);
                let seeds: Vec<(Taped<0>, [f64; 4])> = (0..2).map(|o| (out[o], w[o])).collect();
                tape.complex_second_order(&lanes, &seeds, &mut complex);
                for part in 0..2 {
                    let (a, b) = (real.input_adjoints(part), complex.input_adjoints(part));
                    assert_eq!(
                        bits(a),
                        bits(b),
                        "{case}, {other} at ({x0}, {y0}), part {part}: {a:?} against {b:?}"
                    );
                }
            }
        }
    }

    /// One [`LaneScratch`] handed from a work of one lane count to another
    /// (4 lanes and 2 seeds, 2 lanes, complex 4 lanes, in turn over
    /// recordings of different sizes, each view larger or smaller than the
    /// last): every sweep's input adjoints bit for bit those of a work of
    /// its own that served only its lane count.
    #[test]
    fn one_scratch_serves_every_lane_count() {
        let tape = &mut Tape::<0>::new();
        let (mut own4, mut own2, mut own_c) = (
            SecondOrderWork::<4, 2>::default(),
            SecondOrderWork::<2>::default(),
            ComplexSecondOrderWork::<4>::default(),
        );
        let mut scratch = LaneScratch::default();
        let lanes4 = [[0.3, -1.1, 0.7, 0.25], [-0.6, 0.4, 1.3, -0.9]];
        let lanes2 = [[0.3, -1.1], [-0.6, 0.4]];
        let w = [0.8, -0.35, -1.2, 0.6];
        for (i, (case, other)) in CASES.iter().zip(CASES.iter().rev()).enumerate() {
            let (x0, y0) = POINTS[i % POINTS.len()];
            let out = tape.record(|r| {
                let (x, y) = (r.variable(Dual::new(x0, [])), r.variable(Dual::new(y0, [])));
                [f(case, x, y), f(other, x, y)]
            });
            let mut got: Vec<Vec<u64>> = Vec::new();
            let mut want: Vec<Vec<u64>> = Vec::new();
            // 4 lanes, 2 seeds
            let seeds: Vec<(Taped<0>, [[f64; 4]; 2])> = (0..2)
                .map(|o| (out[o], [w, w.map(|v| v * (o as f64 + 0.5))]))
                .collect();
            let mut work = SecondOrderWork::<4, 2>::from_scratch(scratch);
            tape.second_order(&lanes4, &mut work);
            tape.second_order_sweep(&seeds, &mut work);
            tape.second_order(&lanes4, &mut own4);
            tape.second_order_sweep(&seeds, &mut own4);
            for g in 0..2 {
                got.push(bits(work.input_adjoints(g)));
                want.push(bits(own4.input_adjoints(g)));
            }
            scratch = work.into_scratch();
            // 2 lanes, 1 seed
            let seeds: Vec<(Taped<0>, [[f64; 2]; 1])> =
                (0..2).map(|o| (out[o], [[w[o], w[o + 2]]])).collect();
            let mut work = SecondOrderWork::<2>::from_scratch(scratch);
            tape.second_order(&lanes2, &mut work);
            tape.second_order_sweep(&seeds, &mut work);
            tape.second_order(&lanes2, &mut own2);
            tape.second_order_sweep(&seeds, &mut own2);
            got.push(bits(work.input_adjoints(0)));
            want.push(bits(own2.input_adjoints(0)));
            scratch = work.into_scratch();
            // complex, 4 lanes
            let seeds: Vec<(Taped<0>, [f64; 4])> = (0..2).map(|o| (out[o], w)).collect();
            let mut work = ComplexSecondOrderWork::<4>::from_scratch(scratch);
            tape.complex_second_order(&lanes4, &seeds, &mut work);
            tape.complex_second_order(&lanes4, &seeds, &mut own_c);
            for part in 0..2 {
                got.push(bits(work.input_adjoints(part)));
                want.push(bits(own_c.input_adjoints(part)));
            }
            scratch = work.into_scratch();
            assert_eq!(got, want, "{case}, {other}");
        }
    }

    /// Two outputs in one complex sweep (P = 2) against each one's own
    /// sweep: bit for bit, on every case, each output seeded on both
    /// recorded values with weights of its own and replayed from lanes of
    /// its own.
    #[test]
    fn paired_complex_sweeps_are_each_outputs_own() {
        let tape = &mut Tape::<0>::new();
        let mut single = ComplexSecondOrderWork::<4>::default();
        let mut paired = ComplexSecondOrderWork::<8, 2>::default();
        let lanes = [
            [[0.3, -1.1, 0.7, 0.25], [-0.6, 0.4, 1.3, -0.9]],
            [[-0.45, 0.9, 0.15, -1.3], [1.2, -0.2, -0.5, 0.65]],
        ];
        let w = [[0.8, -0.35, -1.2, 0.6], [0.45, 1.05, 0.2, -0.7]];
        // output p weighs recorded value v with w[(p + v) % 2]
        let weight = |p: usize, v: usize| w[(p + v) % 2];
        let joined = |a: [f64; 4], b: [f64; 4]| {
            std::array::from_fn::<f64, 8, _>(|l| if l < 4 { a[l] } else { b[l - 4] })
        };
        for (case, other) in CASES.iter().zip(CASES.iter().rev()) {
            for (x0, y0) in POINTS {
                let out = tape.record(|r| {
                    let (x, y) = (r.variable(Dual::new(x0, [])), r.variable(Dual::new(y0, [])));
                    [f(case, x, y), f(other, x, y)]
                });
                let pair_lanes: Vec<[f64; 8]> =
                    (0..2).map(|i| joined(lanes[0][i], lanes[1][i])).collect();
                let seeds: Vec<(Taped<0>, [f64; 8])> = (0..2)
                    .map(|v| (out[v], joined(weight(0, v), weight(1, v))))
                    .collect();
                tape.complex_second_order(&pair_lanes, &seeds, &mut paired);
                for p in 0..2 {
                    let seeds: Vec<(Taped<0>, [f64; 4])> =
                        (0..2).map(|v| (out[v], weight(p, v))).collect();
                    tape.complex_second_order(&lanes[p], &seeds, &mut single);
                    for part in 0..2 {
                        let (a, b) = (
                            single.input_adjoints(part),
                            paired.input_adjoints_of(p, part),
                        );
                        assert_eq!(
                            bits(a),
                            bits(b),
                            "{case}, {other} at ({x0}, {y0}), output {p}, part {part}: {a:?} against {b:?}"
                        );
                    }
                }
            }
        }
    }

    /// Three seeds in one blocked sweep (blocks of 2, 1 and 3 lanes of 6,
    /// one block empty) against each seed's own second-order replay and
    /// sweep of its lanes alone: bit for bit (a sign of zero aside), on
    /// every case, each seed on both recorded values.
    #[test]
    fn blocked_sweep_is_each_seeds_own() {
        let bits = |v: &[f64]| bits(&v.iter().map(|x| x + 0.0).collect::<Vec<_>>());
        let tape = &mut Tape::<0>::new();
        let mut blocked = SecondOrderWork::<6, 4>::default();
        let (mut one, mut two, mut three) = (
            SecondOrderWork::<1>::default(),
            SecondOrderWork::<2>::default(),
            SecondOrderWork::<3>::default(),
        );
        let lanes = [
            [0.3, -1.1, 0.7, 0.25, -0.45, 0.9],
            [-0.6, 0.4, 1.3, -0.9, 1.2, -0.2],
        ];
        let w = [
            [0.8, -0.35, -1.2, 0.6, 0.45, 1.05],
            [0.2, -0.7, 0.15, -1.3, -0.5, 0.65],
        ];
        let blocks = [(0, 2), (2, 3), (3, 3), (3, 6)];
        for (case, other) in CASES.iter().zip(CASES.iter().rev()) {
            for (x0, y0) in POINTS {
                let out = tape.record(|r| {
                    let (x, y) = (r.variable(Dual::new(x0, [])), r.variable(Dual::new(y0, [])));
                    [f(case, x, y), f(other, x, y)]
                });
                let seeds: Vec<(Taped<0>, [f64; 6])> = (0..2).map(|v| (out[v], w[v])).collect();
                tape.block_second_order(&lanes, &seeds, &blocks, &mut blocked);
                let part =
                    |i: usize, (s, e): (usize, usize)| -> Vec<f64> { lanes[i][s..e].to_vec() };
                let seed = |v: usize, (s, e): (usize, usize)| -> Vec<f64> { w[v][s..e].to_vec() };
                macro_rules! own {
                    ($work:expr, $n:literal, $block:expr) => {{
                        let b = $block;
                        let l: Vec<[f64; $n]> =
                            (0..2).map(|i| part(i, b).try_into().unwrap()).collect();
                        let s: Vec<(Taped<0>, [[f64; $n]; 1])> = (0..2)
                            .map(|v| (out[v], [seed(v, b).try_into().unwrap()]))
                            .collect();
                        tape.second_order(&l, $work);
                        tape.second_order_sweep(&s, $work);
                        bits($work.input_adjoints(0))
                    }};
                }
                let want = [
                    own!(&mut two, 2, blocks[0]),
                    own!(&mut one, 1, blocks[1]),
                    vec![0; 2],
                    own!(&mut three, 3, blocks[3]),
                ];
                for (g, want) in want.iter().enumerate() {
                    assert_eq!(
                        &bits(blocked.input_adjoints(g)),
                        want,
                        "{case}, {other} at ({x0}, {y0}), seed {g}"
                    );
                }
            }
        }
    }

    /// Two of a work (one per recording compared).
    fn two<W: Default>() -> (W, W) {
        (W::default(), W::default())
    }

    /// Two inputs' lanes and two outputs' seeds, for a sweep of two lanes.
    const LANES: [[f64; 2]; 2] = [[0.3, -1.1], [-0.6, 0.4]];
    const SEEDS: [[f64; 2]; 2] = [[0.8, -0.35], [0.45, 1.05]];

    /// The inputs (x0, y0) of a recording with lanes, DIRECTION in them.
    fn lane_inputs(r: &Recorder<1>, x0: f64, y0: f64) -> (Taped<1>, Taped<1>) {
        let [dx, dy] = DIRECTION;
        (
            r.variable(Dual::new(x0, [dx])),
            r.variable(Dual::new(y0, [dy])),
        )
    }

    /// The first-order sweep of a recording with lanes from `out` (value
    /// seed 0.7, lane seed 1.3): each input's value and lane adjoint.
    fn lane_sweep(tape: &mut Tape<1>, out: Taped<1>) -> Vec<f64> {
        let seed = Adjoint {
            value: 0.7,
            lanes: [1.3],
        };
        tape.reverse(&[(out, seed)]);
        tape.input_adjoints()
            .flat_map(|a| [a.value, a.lanes[0]])
            .collect()
    }

    /// A recording with operations that reach no output (consumers of the
    /// live values among them), swept before and after they are dropped:
    /// the same input adjoints bit for bit (a sign of zero aside) in a
    /// second-order sweep of two seeds, a complex one and a first-order
    /// reverse sweep with lanes; the dropped operations are gone from the
    /// tape, and a value of the old recording is refused.
    #[test]
    fn dropping_what_reaches_no_output_changes_no_sweep() {
        // −0 and +0 alike: a dropped operation passed on zeros
        let bits = |v: &[f64]| bits(&v.iter().map(|x| x + 0.0).collect::<Vec<_>>());
        let (mut full, mut kept) = (Tape::<0>::new(), Tape::<0>::new());
        let (mut real_full, mut real_kept) = two::<SecondOrderWork<2, 2>>();
        let (mut cx_full, mut cx_kept) = two::<ComplexSecondOrderWork<2>>();
        let (lanes, w) = (LANES, SEEDS);
        for (case, other) in CASES.iter().zip(CASES.iter().rev()) {
            for (x0, y0) in POINTS {
                // outputs f(case) and f(other) · x; dead: what else uses them
                let program = |r: &Recorder<0>| {
                    let (x, y) = (r.variable(Dual::new(x0, [])), r.variable(Dual::new(y0, [])));
                    let (a, b) = (f(case, x, y), f(other, x, y) * x);
                    let dead = f(other, a, y) * b + (a * 3.0).sin();
                    ([a, b], dead)
                };
                let (out, _) = full.record(program);
                let (mut out_kept, dead) = kept.record(program);
                kept.retain_reaching(&mut out_kept);
                assert!(kept.len() < full.len(), "{case}, {other}: nothing dropped");
                let real_seeds = |o: [Taped<0>; 2]| -> Vec<(Taped<0>, [[f64; 2]; 2])> {
                    (0..2).map(|v| (o[v], [w[v], w[1 - v]])).collect()
                };
                full.second_order(&lanes, &mut real_full);
                full.second_order_sweep(&real_seeds(out), &mut real_full);
                kept.second_order(&lanes, &mut real_kept);
                kept.second_order_sweep(&real_seeds(out_kept), &mut real_kept);
                let cx_seeds = |o: [Taped<0>; 2]| -> Vec<(Taped<0>, [f64; 2])> {
                    (0..2).map(|v| (o[v], w[v])).collect()
                };
                full.complex_second_order(&lanes, &cx_seeds(out), &mut cx_full);
                kept.complex_second_order(&lanes, &cx_seeds(out_kept), &mut cx_kept);
                for g in 0..2 {
                    assert_eq!(
                        bits(real_full.input_adjoints(g)),
                        bits(real_kept.input_adjoints(g)),
                        "{case}, {other} at ({x0}, {y0}): real seed {g}"
                    );
                    assert_eq!(
                        bits(cx_full.input_adjoints(g)),
                        bits(cx_kept.input_adjoints(g)),
                        "{case}, {other} at ({x0}, {y0}): complex part {g}"
                    );
                }
                let refused = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    kept.second_order_sweep(&[(dead, [[1.0; 2]; 2])], &mut real_kept)
                }));
                assert!(refused.is_err(), "a dropped value seeded a sweep");
            }
        }
        // with lanes recorded (Tape<1>): the first-order sweep of value and lane
        let (mut full, mut kept) = (Tape::<1>::new(), Tape::<1>::new());
        for case in CASES {
            for (x0, y0) in POINTS {
                let program = |r: &Recorder<1>| {
                    let (x, y) = lane_inputs(r, x0, y0);
                    let a = f(case, x, y);
                    let _dead = a * a + y;
                    a * x
                };
                let out = full.record(program);
                let mut out_kept = [kept.record(program)];
                kept.retain_reaching(&mut out_kept);
                assert_eq!(
                    bits(&lane_sweep(&mut full, out)),
                    bits(&lane_sweep(&mut kept, out_kept[0])),
                    "{case} at ({x0}, {y0})"
                );
            }
        }
    }

    /// A recording of sums (left- and right-nested chains, weighted terms,
    /// a term used twice, a partial sum that is an output itself) around
    /// every operation, its sums folded or not (both cut to what reaches
    /// the outputs): fewer nodes, and the same input adjoints to rounding
    /// in a second-order sweep of two seeds, a complex one, a blocked one
    /// and a first-order one, and with lanes recorded (Tape<1>) in the
    /// first-order sweep of value and lane; a value of the unfolded
    /// recording is refused.
    #[test]
    fn folding_sums_changes_no_sweep_beyond_rounding() {
        let (mut full, mut folded) = (Tape::<0>::new(), Tape::<0>::new());
        let (mut real_full, mut real_folded) = two::<SecondOrderWork<2, 2>>();
        let (mut cx_full, mut cx_folded) = two::<ComplexSecondOrderWork<2>>();
        let (mut block_full, mut block_folded) = two::<SecondOrderWork<2, 2>>();
        let (mut first_full, mut first_folded) = two::<SecondOrderWork<0, 2>>();
        let (lanes, w) = (LANES, SEEDS);
        for (case, other) in CASES.iter().zip(CASES.iter().rev()) {
            for (x0, y0) in POINTS {
                let program = |r: &Recorder<0>| {
                    let (x, y) = (r.variable(Dual::new(x0, [])), r.variable(Dual::new(y0, [])));
                    let (a, b) = (f(case, x, y), f(other, x, y));
                    // Σ_k (a·c_k + b·y): left-nested, the first terms' sum an output
                    let mut left = a * 0.5 + b;
                    let partial = left;
                    for k in 1..7 {
                        left = left + a * (0.3 * k as f64) - b * y;
                    }
                    // right-nested, with a term twice and a product of sums
                    let mut right = x - y;
                    for k in 0..5 {
                        right = (a * x + b * (k as f64)) + (right - a);
                    }
                    let product = (left + right) * (a - b * 2.0);
                    ([product.sin() + left * right + right * y, partial], partial)
                };
                let (mut out_full, _) = full.record(program);
                full.retain_reaching(&mut out_full);
                let (mut out, old) = folded.record(program);
                folded.retain_reaching_and_fold(&mut out);
                assert!(folded.len() < full.len(), "{case}, {other}: nothing folded");
                let real_seeds = |o: [Taped<0>; 2]| -> Vec<(Taped<0>, [[f64; 2]; 2])> {
                    (0..2).map(|v| (o[v], [w[v], w[1 - v]])).collect()
                };
                let cx_seeds = |o: [Taped<0>; 2]| -> Vec<(Taped<0>, [f64; 2])> {
                    (0..2).map(|v| (o[v], w[v])).collect()
                };
                let first_seeds = |o: [Taped<0>; 2]| -> Vec<(Taped<0>, [f64; 2])> {
                    (0..2).map(|v| (o[v], [w[v][0], w[1 - v][1]])).collect()
                };
                full.second_order(&lanes, &mut real_full);
                full.second_order_sweep(&real_seeds(out_full), &mut real_full);
                folded.second_order(&lanes, &mut real_folded);
                folded.second_order_sweep(&real_seeds(out), &mut real_folded);
                full.complex_second_order(&lanes, &cx_seeds(out_full), &mut cx_full);
                folded.complex_second_order(&lanes, &cx_seeds(out), &mut cx_folded);
                let blocks = [(0, 1), (1, 2)];
                full.block_second_order(&lanes, &cx_seeds(out_full), &blocks, &mut block_full);
                folded.block_second_order(&lanes, &cx_seeds(out), &blocks, &mut block_folded);
                full.gradients(&first_seeds(out_full), &mut first_full);
                folded.gradients(&first_seeds(out), &mut first_folded);
                let pairs = [
                    ("real", &real_full, &real_folded),
                    ("blocked", &block_full, &block_folded),
                ]
                .into_iter()
                .flat_map(|(what, a, b)| {
                    (0..2).map(move |g| (what, a.input_adjoints(g), b.input_adjoints(g)))
                })
                .chain((0..2).map(|g| {
                    (
                        "complex",
                        cx_full.input_adjoints(g),
                        cx_folded.input_adjoints(g),
                    )
                }))
                .chain((0..2).map(|g| {
                    (
                        "first-order",
                        first_full.input_adjoints(g),
                        first_folded.input_adjoints(g),
                    )
                }));
                for (what, want, got) in pairs {
                    let scale = want.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
                    for (a, b) in want.iter().zip(got) {
                        assert!(
                            (a - b).abs() <= 1e-13 * scale,
                            "{case}, {other} at ({x0}, {y0}), {what}: {a} against {b}"
                        );
                    }
                }
                let refused = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    folded.second_order_sweep(&[(old, [[1.0; 2]; 2])], &mut real_folded)
                }));
                assert!(
                    refused.is_err(),
                    "a value of the unfolded recording seeded a sweep"
                );
            }
        }
        let (mut full, mut folded) = (Tape::<1>::new(), Tape::<1>::new());
        for case in CASES {
            for (x0, y0) in POINTS {
                let program = |r: &Recorder<1>| {
                    let (x, y) = lane_inputs(r, x0, y0);
                    let a = f(case, x, y);
                    let mut sum = a + y;
                    for k in 1..5 {
                        sum = sum + a * (k as f64) - x;
                    }
                    [sum * a + (sum - y) * x]
                };
                let mut out_full = full.record(program);
                full.retain_reaching(&mut out_full);
                let mut out = folded.record(program);
                folded.retain_reaching_and_fold(&mut out);
                assert!(folded.len() < full.len(), "{case}: nothing folded");
                let (want, got) = (
                    lane_sweep(&mut full, out_full[0]),
                    lane_sweep(&mut folded, out[0]),
                );
                let scale = want.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
                for (a, b) in want.iter().zip(&got) {
                    assert!(
                        (a - b).abs() <= 1e-13 * scale,
                        "{case} at ({x0}, {y0}): {a} against {b}"
                    );
                }
            }
        }
    }

    /// Taped<1> with the direction in its lane, seeded on the lane (and on
    /// the value): the value-part adjoints are the Hessian times the
    /// direction (plus the gradient times the value seed), the lane adjoints
    /// the gradient, against the second derivatives of Dual<2, Dual<1>>.
    #[test]
    fn second_order_adjoints_match_nested_duals() {
        let mut tape = Tape::<1>::new();
        let [dx, dy] = DIRECTION;
        let (value_seed, lane_seed) = (0.7, 1.3);
        for case in CASES {
            for (x0, y0) in POINTS {
                let out = tape.record(|r| {
                    f(
                        case,
                        r.variable(Dual::new(x0, [dx])),
                        r.variable(Dual::new(y0, [dy])),
                    )
                });
                let seed = Adjoint {
                    value: value_seed,
                    lanes: [lane_seed],
                };
                tape.reverse(&[(out, seed)]);
                let lift = |v: f64, d: f64, j: usize| {
                    Dual::<2, Dual<1>>::new(
                        Dual::new(v, [d]),
                        std::array::from_fn(|i| Dual::constant(if i == j { 1.0 } else { 0.0 })),
                    )
                };
                let nested = f(case, lift(x0, dx, 0), lift(y0, dy, 1));
                for (j, adj) in tape.input_adjoints().enumerate() {
                    let (gradient, hessian_direction) = (nested.eps[j].re, nested.eps[j].eps[0]);
                    let what = format!("{case} at ({x0}, {y0}), z{j}");
                    close(adj.lanes[0], lane_seed * gradient, &format!("{what}: lane"));
                    close(
                        adj.value,
                        value_seed * gradient + lane_seed * hessian_direction,
                        &format!("{what}: value"),
                    );
                }
            }
        }
    }

    /// The value parts (value and lanes) are Dual's own, bit for bit.
    #[test]
    fn values_are_bit_identical_to_dual() {
        let mut tape = Tape::<2>::new();
        for case in CASES {
            for (x0, y0) in POINTS {
                let (dx, dy) = ([0.3, -1.1], [2.0, 0.4]);
                let out = tape.record(|r| {
                    f(
                        case,
                        r.variable(Dual::new(x0, dx)),
                        r.variable(Dual::new(y0, dy)),
                    )
                });
                let fwd = f(case, Dual::new(x0, dx), Dual::new(y0, dy));
                let bits = |d: Dual<2>| [d.re, d.eps[0], d.eps[1]].map(f64::to_bits);
                assert_eq!(bits(out.dual()), bits(fwd), "{case} at ({x0}, {y0})");
            }
        }
    }

    /// Operations between constants record nothing, on the tape or off it.
    #[test]
    fn constants_record_nothing() {
        let c = Taped::<1>::constant(0.7);
        let off = (c.sin() * 2.0 + c.sqrt()).div_from(1.0).atan2(c) * c;
        assert!(!off.is_recorded());
        let mut tape = Tape::<1>::new();
        let (inside, x) = tape.record(|r| {
            let x = r.variable(Dual::new(0.3, [1.0]));
            ((c.sin() * 2.0 + c.sqrt()).div_from(1.0).atan2(c) * c, x)
        });
        assert_eq!(tape.len(), 1, "the input alone");
        assert!(!inside.is_recorded() && x.is_recorded());
        assert_eq!(inside.dual(), off.dual());
    }

    /// Seeds add up: a value seeded twice, two outputs seeded at once.
    #[test]
    fn seeds_add_up() {
        let mut tape = Tape::<0>::new();
        let (a, b) = tape.record(|r| {
            let x = r.variable(Dual::new(0.4, []));
            (x * x, x.sin())
        });
        let one = Adjoint::value(1.0);
        tape.reverse(&[(a, one), (a, one), (b, Adjoint::value(3.0))]);
        let g = tape.input_adjoints().next().unwrap().value;
        close(g, 2.0 * 0.8 + 3.0 * 0.4f64.cos(), "seeds");
    }

    /// A second recording of the same evaluation reuses the first one's
    /// memory: nothing is reallocated in steady state.
    #[test]
    fn recording_again_reuses_the_memory() {
        let mut tape = Tape::<3>::new();
        let run = |tape: &mut Tape<3>| {
            let out = tape.record(|r| {
                let x = r.variable(Dual::new(0.2, [1.0, 0.0, 0.5]));
                let mut s = x;
                for k in 0..1000 {
                    s = (s * x + k as f64).sin() * 0.5 + x.cos();
                }
                s
            });
            tape.reverse(&[(out, Adjoint::lanes([1.0, 1.0, 1.0]))]);
            let r = &tape.recording;
            (r.nodes.as_ptr(), r.second.as_ptr(), tape.adjoints.as_ptr())
        };
        let first = run(&mut tape);
        let len = tape.len();
        assert!(len > 3000, "{len} nodes");
        assert_eq!(run(&mut tape), first);
        assert_eq!(tape.len(), len);
    }

    /// Sweeps of recordings of other lengths in between (the adjoints the
    /// sweeps leave behind are cleared, not the whole array) change nothing.
    #[test]
    fn sweeps_after_other_recordings_match_a_fresh_tape() {
        let short = |tape: &mut Tape<2>| {
            let out = tape.record(|r| {
                let x = r.variable(Dual::new(0.3, [1.0, -0.5]));
                let y = r.variable(Dual::new(-1.2, [0.25, 2.0]));
                (x * y).sin() * x - y / x
            });
            tape.reverse(&[(
                out,
                Adjoint {
                    value: 0.5,
                    lanes: [1.0, -2.0],
                },
            )]);
            tape.input_adjoints().collect::<Vec<_>>()
        };
        let long = |tape: &mut Tape<2>| {
            let out = tape.record(|r| {
                let x = r.variable(Dual::new(0.7, [0.5, 1.0]));
                (0..200).fold(x, |s, k| (s * x).cos() + k as f64)
            });
            tape.reverse(&[(
                out,
                Adjoint {
                    value: 1.0,
                    lanes: [3.0, 1.0],
                },
            )]);
            tape.reverse(&[(
                out,
                Adjoint {
                    value: -1.0,
                    lanes: [1.0, 1.0],
                },
            )]);
        };
        let fresh = short(&mut Tape::new());
        let mut tape = Tape::new();
        long(&mut tape);
        assert_eq!(short(&mut tape), fresh);
        assert_eq!(short(&mut tape), fresh, "twice");
        long(&mut tape);
        assert_eq!(short(&mut tape), fresh, "after a longer one again");
    }

    #[test]
    #[should_panic(expected = "outside its recording")]
    fn a_value_used_after_its_recording_panics() {
        let mut tape = Tape::<0>::new();
        let x = tape.record(|r| r.variable(Dual::new(1.0, [])));
        let _ = x * x;
    }

    #[test]
    #[should_panic(expected = "outside its recording")]
    fn a_value_of_another_recording_panics() {
        let mut first = Tape::<0>::new();
        let x = first.record(|r| r.variable(Dual::new(1.0, [])));
        let mut second = Tape::<0>::new();
        second.record(|r| r.variable(Dual::new(2.0, [])) * x);
    }

    #[test]
    #[should_panic(expected = "another recording")]
    fn seeding_a_value_of_an_earlier_recording_panics() {
        let mut tape = Tape::<0>::new();
        let x = tape.record(|r| r.variable(Dual::new(1.0, [])));
        tape.record(|r| r.variable(Dual::new(1.0, [])));
        tape.reverse(&[(x, Adjoint::value(1.0))]);
    }
}
