//! An in-place radix sort by a `u32` key (an American flag sort: most significant digit
//! first, each digit's buckets filled by cycling elements into place), for lists of
//! corners with their frames that are too large to sort fast by comparison and too large
//! to copy.
//!
//! Each level counts its slice's digits, then moves every element straight to its
//! bucket, so it reads and writes each element about twice; buckets of at most
//! [`SMALL`] elements are finished by comparison. Unstable: elements with equal keys end
//! in any order (the callers' keys are distinct). No memory but the counts.

/// Bits a digit takes: 2048 buckets a level.
const DIGIT_BITS: u32 = 11;
const BUCKETS: usize = 1 << DIGIT_BITS;
/// Slices up to this long are sorted by comparison (cheaper than a level of counts).
const SMALL: usize = 256;

/// Sorts `items` by `key` in place.
pub(crate) fn sort_by_key<T: Copy>(items: &mut [T], key: impl Fn(&T) -> u32 + Copy) {
    let max = items.iter().map(key).max().unwrap_or(0);
    let bits = u32::BITS - max.leading_zeros();
    level(items, key, bits.saturating_sub(DIGIT_BITS));
}

/// Sorts `items` by the bits of `key` from `shift` up (the bits above `shift +
/// DIGIT_BITS` are equal across `items`), then each bucket by the bits below.
fn level<T: Copy>(items: &mut [T], key: impl Fn(&T) -> u32 + Copy, shift: u32) {
    if items.len() <= SMALL {
        items.sort_unstable_by_key(key);
        return;
    }
    let digit = |x: &T| ((key(x) >> shift) as usize) & (BUCKETS - 1);
    let mut end = vec![0usize; BUCKETS];
    for x in items.iter() {
        end[digit(x)] += 1;
    }
    let mut total = 0;
    for e in end.iter_mut() {
        total += *e;
        *e = total;
    }
    // next[b]: bucket b's first position not yet holding one of its own.
    let mut next: Vec<usize> = std::iter::once(0)
        .chain(end[..BUCKETS - 1].iter().copied())
        .collect();
    let starts = next.clone();
    for b in 0..BUCKETS {
        while next[b] < end[b] {
            let i = next[b];
            let mut x = items[i];
            let mut d = digit(&x);
            // Carry x to its bucket, taking the element there, until one belongs at i.
            while d != b {
                let j = next[d];
                next[d] += 1;
                std::mem::swap(&mut x, &mut items[j]);
                d = digit(&x);
            }
            items[i] = x;
            next[b] += 1;
        }
    }
    if shift == 0 {
        return;
    }
    let below = shift.saturating_sub(DIGIT_BITS);
    for (&a, &b) in starts.iter().zip(&end) {
        if b - a > 1 {
            level(&mut items[a..b], key, below);
        }
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::sort_by_key;

    proptest! {
        /// The keys come out ascending and the elements are the same multiset: against
        /// the standard sort, on small lists and lists of one counting level, with keys
        /// of every width and repeated keys.
        #[test]
        fn sorts_like_the_standard_sort(
            keys in prop::collection::vec(any::<u32>(), 0..3000),
            width in 1u32..=32,
        ) {
            let mask = if width == 32 { u32::MAX } else { (1 << width) - 1 };
            let mut items: Vec<(u32, usize)> =
                keys.iter().enumerate().map(|(i, &k)| (k & mask, i)).collect();
            let mut expected = items.clone();
            expected.sort_unstable();
            sort_by_key(&mut items, |x| x.0);
            prop_assert!(items.windows(2).all(|w| w[0].0 <= w[1].0));
            items.sort_unstable();
            prop_assert_eq!(items, expected);
        }
    }

    /// Large lists of distinct keys end sorted: a permutation whose top-level buckets
    /// are at most [`SMALL`] long (all finished by comparison), and consecutive keys
    /// from an offset, whose buckets are twice that and take a second counting level.
    #[test]
    fn sorts_large_lists_on_every_level() {
        // Multiplying by an odd number permutes 0..2^19.
        let mut items: Vec<u32> = (0..300_000u32)
            .map(|i| i.wrapping_mul(2_654_435_761) & ((1 << 19) - 1))
            .collect();
        sort_by_key(&mut items, |&x| x);
        assert!(items.windows(2).all(|w| w[0] < w[1]));
        // 2^20 + 0..300 000, reversed: 21 bits, so the top digit is bits 10..20 and each
        // bucket holds 1024 keys, in descending order until the second level sorts them.
        let mut items: Vec<u32> = (0..300_000u32).rev().map(|i| (1 << 20) + i).collect();
        const { assert!(1 << 10 > super::SMALL) };
        sort_by_key(&mut items, |&x| x);
        assert!(items.windows(2).all(|w| w[0] < w[1]));
    }
}
