//! [`SmallList`]: a list that keeps its first `N` items inline and spills to the heap after.
//!
//! Most superpoints hold one or two views, scales and labels. Keeping those inside the
//! superpoint means a neighbour query reads one contiguous record per superpoint instead of
//! chasing three heap blocks, and creating a superpoint allocates nothing.

/// Up to `N` items inline, then a `Vec`.
#[derive(Debug, Clone)]
pub(crate) enum SmallList<T: Copy, const N: usize> {
    /// `len ≤ N` items in `items[..len]`; the rest are copies of the first (never read).
    Inline { len: u8, items: [T; N] },
    /// More than `N` items.
    Heap(Vec<T>),
}

impl<T: Copy, const N: usize> SmallList<T, N> {
    /// A list holding `first` only.
    pub(crate) fn one(first: T) -> Self {
        SmallList::Inline {
            len: 1,
            items: [first; N],
        }
    }

    /// A list of `items` (empty is allowed).
    pub(crate) fn from_vec(items: Vec<T>) -> Self {
        match items.first() {
            Some(&first) if items.len() <= N => {
                let mut inline = [first; N];
                inline[..items.len()].copy_from_slice(&items);
                SmallList::Inline {
                    len: items.len() as u8,
                    items: inline,
                }
            }
            _ => SmallList::Heap(items),
        }
    }

    pub(crate) fn as_slice(&self) -> &[T] {
        match self {
            SmallList::Inline { len, items } => &items[..usize::from(*len)],
            SmallList::Heap(v) => v,
        }
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [T] {
        match self {
            SmallList::Inline { len, items } => &mut items[..usize::from(*len)],
            SmallList::Heap(v) => v,
        }
    }

    /// Inserts `item` at `index ≤ len`.
    pub(crate) fn insert(&mut self, index: usize, item: T) {
        match self {
            SmallList::Inline { len, items } if usize::from(*len) < N => {
                let n = usize::from(*len);
                items.copy_within(index..n, index + 1);
                items[index] = item;
                *len += 1;
            }
            SmallList::Inline { items, .. } => {
                let mut v = Vec::with_capacity(2 * N + 1);
                v.extend_from_slice(items);
                v.insert(index, item);
                *self = SmallList::Heap(v);
            }
            SmallList::Heap(v) => v.insert(index, item),
        }
    }

    pub(crate) fn push(&mut self, item: T) {
        let n = self.as_slice().len();
        self.insert(n, item);
    }
}

impl<T: Copy + PartialEq, const N: usize> PartialEq for SmallList<T, N> {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spills_to_the_heap_and_keeps_order() {
        let mut l: SmallList<i32, 2> = SmallList::one(5);
        l.push(7);
        assert!(matches!(l, SmallList::Inline { len: 2, .. }));
        l.insert(0, 1);
        assert!(matches!(l, SmallList::Heap(_)));
        l.push(9);
        l.insert(2, 6);
        assert_eq!(l.as_slice(), &[1, 5, 6, 7, 9]);
        l.as_mut_slice()[0] = 0;
        assert_eq!(l, SmallList::from_vec(vec![0, 5, 6, 7, 9]));
        let mut m: SmallList<i32, 3> = SmallList::one(4);
        m.insert(0, 2);
        m.insert(1, 3);
        assert_eq!(m.as_slice(), &[2, 3, 4]);
        assert_eq!(m, SmallList::from_vec(vec![2, 3, 4]));
        assert!(matches!(
            SmallList::<i32, 3>::from_vec(vec![1, 2]),
            SmallList::Inline { len: 2, .. }
        ));
    }
}
