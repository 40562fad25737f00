//! Helpers that let passes run in parallel and still give the same bits for any thread count:
//! the worker pool, a writer to disjoint slots of one slice, and splits into fixed pieces.

/// Writes to distinct elements of one slice from several threads at once.
pub struct DisjointWriter<'a, T> {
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

/// Split `slice` into consecutive pieces `bounds[k]..bounds[k + 1]` (bounds ascending, starting
/// at 0 and ending at the slice length), for parallel work on variable-size groups.
pub fn split_by_bounds<'a, T>(mut slice: &'a mut [T], bounds: &[usize]) -> Vec<&'a mut [T]> {
    let mut parts = Vec::with_capacity(bounds.len().saturating_sub(1));
    for w in bounds.windows(2) {
        let (head, tail) = slice.split_at_mut(w[1] - w[0]);
        parts.push(head);
        slice = tail;
    }
    parts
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
