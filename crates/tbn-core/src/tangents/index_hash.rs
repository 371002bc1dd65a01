//! A hash for vertex and corner indices, the keys of the tangent methods' sparse maps.
//!
//! std's default hash (SipHash-1-3) resists chosen keys at about 20 ns a lookup; these
//! keys are a mesh's own indices, so a multiply does. The product's high half is folded
//! into the low half, which hashbrown takes as the bucket: the low bits of a plain
//! product depend only on the key's low bits, so keys with a power-of-two stride (every
//! 1024th vertex of a grid) would share buckets.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// [`IndexMap`]'s hasher: see the module documentation.
#[derive(Default, Clone, Copy)]
pub(crate) struct IndexHasher(u64);

/// 2⁶⁴ / φ, odd: a multiply by it spreads consecutive keys over the whole word.
const MULTIPLIER: u64 = 0x9e37_79b9_7f4a_7c15;

impl Hasher for IndexHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(MULTIPLIER);
        }
    }

    fn write_u32(&mut self, key: u32) {
        self.0 = (self.0 ^ u64::from(key)).wrapping_mul(MULTIPLIER);
    }

    fn finish(&self) -> u64 {
        self.0 ^ (self.0 >> 32)
    }
}

/// A map keyed by vertex or corner index, with [`IndexHasher`].
pub(crate) type IndexMap<V> = HashMap<u32, V, BuildHasherDefault<IndexHasher>>;

#[cfg(test)]
mod tests {
    use std::hash::{BuildHasher, BuildHasherDefault};

    use super::IndexHasher;

    /// Keys a power of two apart, which a plain product would send to one bucket of a
    /// 1024-bucket table, spread over its buckets; and the map works as a map.
    #[test]
    fn strided_keys_spread_over_the_buckets() {
        let build = BuildHasherDefault::<IndexHasher>::default();
        for stride in [1u32, 1024, 4096, 1 << 16] {
            let mut buckets = vec![0u32; 1024];
            for i in 0..4096u32 {
                buckets[(build.hash_one(i.wrapping_mul(stride)) & 1023) as usize] += 1;
            }
            let fullest = buckets.iter().max().copied().unwrap_or(0);
            // 4 keys a bucket on average; a bad hash puts hundreds in one.
            assert!(
                fullest <= 16,
                "stride {stride}: {fullest} keys in one bucket"
            );
        }
        let mut map = super::IndexMap::default();
        for i in 0..1000u32 {
            map.insert(i * 4096, i);
        }
        assert!((0..1000u32).all(|i| map.get(&(i * 4096)) == Some(&i)));
        assert_eq!(map.get(&1), None);
    }
}
