//! Memory kept per thread from one evaluation to the next: tapes and sweep
//! scratch of tens of MB (a recording's nodes, a replay's lanes and
//! adjoints), which in fresh memory are faulted in page by page as they are
//! first written, at a cost that exceeded the sweeps over them. A value of
//! some kind is taken, used and kept again; a thread keeps at most
//! [`KEPT_PER_KIND`] values of one kind. Reuse changes no number: a tape
//! clears itself when it records, and a sweep leaves its scratch zero.

use std::any::Any;
use std::cell::RefCell;

/// The most values of one kind a thread keeps (a baseline's adjoint
/// passes hold one tape per representative azimuth: 1 in hover, 2 in
/// forward flight at 4 blades and 8 azimuths).
pub const KEPT_PER_KIND: usize = 4;

thread_local! {
    static KEPT: RefCell<Vec<Box<dyn Any>>> = const { RefCell::new(Vec::new()) };
}

/// A value of kind `W` this thread kept, or a new one (also when every
/// kept one is in use further up this thread's stack).
pub fn take<W: Default + 'static>() -> W {
    KEPT.try_with(|k| {
        let mut k = k.borrow_mut();
        let at = k.iter().position(|w| w.is::<W>())?;
        Some(k.swap_remove(at))
    })
    .ok()
    .flatten()
    .map(|w| *w.downcast::<W>().expect("the kept value is of this kind"))
    .unwrap_or_default()
}

/// Keeps `w` on this thread for a later [`take`] (dropped when the thread
/// keeps [`KEPT_PER_KIND`] of its kind already, or is ending).
pub fn keep<W: 'static>(w: W) {
    let _ = KEPT.try_with(|k| {
        let mut k = k.borrow_mut();
        if k.iter().filter(|v| v.is::<W>()).count() < KEPT_PER_KIND {
            k.push(Box::new(w));
        }
    });
}

/// `f` on a kept value of kind `W` ([`take`], then [`keep`]; a panic in `f`
/// drops it).
pub fn with_kept<W: Default + 'static, R>(f: impl FnOnce(&mut W) -> R) -> R {
    let mut w = take::<W>();
    let out = f(&mut w);
    keep(w);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A kept value comes back on this thread's next take, of its kind only,
    /// and a thread keeps at most KEPT_PER_KIND of a kind.
    #[test]
    fn kept_values_come_back_by_kind_and_are_bounded() {
        std::thread::spawn(|| {
            keep(vec![1u8, 2, 3]);
            assert!(
                take::<Vec<u16>>().is_empty(),
                "another kind is not handed out"
            );
            assert_eq!(take::<Vec<u8>>(), vec![1, 2, 3]);
            assert!(take::<Vec<u8>>().is_empty(), "taken once");
            for i in 0..KEPT_PER_KIND + 2 {
                keep(vec![i as u8]);
            }
            let mut back: Vec<Vec<u8>> = (0..KEPT_PER_KIND + 2).map(|_| take()).collect();
            back.retain(|v| !v.is_empty());
            assert_eq!(back.len(), KEPT_PER_KIND);
            // with_kept hands the value to f and keeps it after
            with_kept(|v: &mut Vec<u8>| v.push(7));
            assert_eq!(take::<Vec<u8>>(), vec![7]);
        })
        .join()
        .unwrap();
    }
}
