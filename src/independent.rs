//! Loops of independent evaluations: the columns of the trim Jacobian, the
//! trim residual along each mode-shape direction, the linearization along
//! each direction of the total sensitivities. The physics states each such
//! loop as a map over indices and its caller chooses how it runs: in order
//! ([`InOrder`], the library's default and the tests'), or on the sweep's
//! thread pool (`sweep::sensitivities`). The results come back in index
//! order either way, so they do not depend on how the loop ran.

/// Runs `f(0), …, f(count − 1)` and returns the results in that order.
pub trait Independent: Sync {
    fn map<T, F>(&self, count: usize, f: F) -> Vec<T>
    where
        T: Send,
        F: Fn(usize) -> T + Sync;
}

/// One after the other, on the calling thread.
#[derive(Debug, Clone, Copy, Default)]
pub struct InOrder;

impl Independent for InOrder {
    fn map<T, F>(&self, count: usize, f: F) -> Vec<T>
    where
        T: Send,
        F: Fn(usize) -> T + Sync,
    {
        (0..count).map(f).collect()
    }
}
