//! Helpers that let passes run in parallel and still give the same bits for any thread count:
//! the worker pool, a writer to disjoint slots of one slice, and one slice in disjoint pieces.

/// Writes to distinct elements of one slice from several threads at once.
pub(crate) struct DisjointWriter<'a, T> {
    ptr: *mut T,
    len: usize,
    _slice: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: the writer only performs writes to distinct indices (the contract of `write`), and
// values of T move between threads by value.
unsafe impl<T: Send> Send for DisjointWriter<'_, T> {}
unsafe impl<T: Send> Sync for DisjointWriter<'_, T> {}

impl<'a, T> DisjointWriter<'a, T> {
    /// A writer over `slice`.
    pub fn new(slice: &'a mut [T]) -> Self {
        Self {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _slice: std::marker::PhantomData,
        }
    }

    /// Store `value` at `index`.
    ///
    /// # Safety
    /// No two calls during the writer's life may use the same index (the force pass writes slot
    /// `incoming_slot[k]` once for each pair k, and the slots are a permutation).
    #[inline(always)]
    pub unsafe fn write(&self, index: usize, value: T) {
        assert!(index < self.len);
        // SAFETY: in bounds (checked above) and not aliased (the caller's contract).
        unsafe { self.ptr.add(index).write(value) }
    }
}

/// One slice handed to parallel work items in the consecutive pieces `bounds[k]..bounds[k + 1]`
/// (variable-size groups: a chunk's pairs, a body chunk's subspheres), without building a list of
/// sub-slices each step.
pub(crate) struct DisjointPieces<'a, T> {
    ptr: *mut T,
    bounds: &'a [usize],
    _slice: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: each piece is handed out once (the contract of `piece`), and pieces do not overlap.
unsafe impl<T: Send> Send for DisjointPieces<'_, T> {}
unsafe impl<T: Send> Sync for DisjointPieces<'_, T> {}

impl<'a, T> DisjointPieces<'a, T> {
    /// The pieces of `slice` between `bounds` (ascending, from 0 to the slice length).
    pub fn new(slice: &'a mut [T], bounds: &'a [usize]) -> Self {
        assert!(bounds.first().is_none_or(|&b| b == 0));
        assert!(bounds.last().is_none_or(|&b| b == slice.len()));
        assert!(bounds.windows(2).all(|w| w[0] <= w[1]));
        Self {
            ptr: slice.as_mut_ptr(),
            bounds,
            _slice: std::marker::PhantomData,
        }
    }

    /// Piece `k`.
    ///
    /// # Safety
    /// No two calls during the value's life may ask for the same piece (each work item takes
    /// its own chunk's piece once).
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn piece(&self, k: usize) -> &'a mut [T] {
        let (lo, hi) = (self.bounds[k], self.bounds[k + 1]);
        // SAFETY: within the slice (bounds checked ascending up to its length in `new`) and not
        // aliased (pieces are disjoint and each is taken once, the caller's contract).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(lo), hi - lo) }
    }
}

/// A rayon pool of `threads` workers (default: one per core), for the time loop to run in.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    builder
        .build()
        .map_err(|e| format!("cannot start the worker threads: {e}"))
}
