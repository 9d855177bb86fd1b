//! Seeded mutations of a corpus, in the manner of AFL's havoc stage: bit
//! flips, random and "interesting" bytes and integers (0, -1, the signed
//! extremes, lengths just past a buffer), small arithmetic, deleted,
//! duplicated and inserted blocks, truncation, splicing two seeds, and the
//! target's own dictionary of tokens. Input `i` of seed `s` depends only on
//! (`s`, `i`) and the corpus, so any input of a long run can be made again
//! on its own (`oil-fuzz --from I --inputs 1`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Values that break length and index arithmetic.
const INTERESTING_U32: &[u32] =
    &[0, 1, 0x7f, 0x80, 0xff, 0x100, 0x7fff, 0x8000, 0xffff, 0x1_0000, 0x7fff_ffff, 0x8000_0000, 0xffff_fff0, 0xffff_ffff];
const INTERESTING_U64: &[u64] = &[u64::MAX, u64::MAX / 2, 1 << 40, 1 << 56, 0x3000_0000_0000_0000];
/// How far one input may grow past its seed, bytes.
const MAX_GROWTH: usize = 4096;

/// Makes inputs from a corpus.
pub struct Mutator<'a> {
    corpus: &'a [Vec<u8>],
    dictionary: &'a [&'a [u8]],
    seed: u64,
}

impl<'a> Mutator<'a> {
    /// Mutates `corpus` (at least one seed) with `dictionary`'s tokens, seeded by `seed`.
    pub fn new(corpus: &'a [Vec<u8>], dictionary: &'a [&'a [u8]], seed: u64) -> Mutator<'a> {
        assert!(!corpus.is_empty(), "a corpus needs at least one seed");
        Mutator { corpus, dictionary, seed }
    }

    /// Input number `i`: a seed with 1 to 8 stacked mutations (input 0 of
    /// each seed is the seed itself, so the corpus is run as it is first).
    pub fn input(&self, i: u64) -> Vec<u8> {
        if (i as usize) < self.corpus.len() {
            return self.corpus[i as usize].clone();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ i.rotate_left(17) ^ i);
        let mut data = self.corpus[rng.random_range(0..self.corpus.len())].clone();
        let limit = data.len() + MAX_GROWTH;
        for _ in 0..rng.random_range(1..=8) {
            self.mutate_once(&mut data, &mut rng);
            data.truncate(limit);
        }
        data
    }

    fn mutate_once(&self, data: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
        let len = data.len();
        let pos = |rng: &mut ChaCha8Rng, len: usize| if len == 0 { 0 } else { rng.random_range(0..len) };
        match rng.random_range(0..11) {
            0 if len > 0 => {
                let p = pos(rng, len);
                data[p] ^= 1 << rng.random_range(0..8);
            }
            1 if len > 0 => {
                let p = pos(rng, len);
                data[p] = rng.random();
            }
            2 if len >= 4 => {
                let p = rng.random_range(0..=len - 4);
                let v = INTERESTING_U32[rng.random_range(0..INTERESTING_U32.len())];
                let v = if rng.random() { v } else { v.swap_bytes() };
                data[p..p + 4].copy_from_slice(&v.to_le_bytes());
            }
            3 if len >= 8 => {
                let p = rng.random_range(0..=len - 8);
                data[p..p + 8].copy_from_slice(&INTERESTING_U64[rng.random_range(0..INTERESTING_U64.len())].to_le_bytes());
            }
            4 if len >= 4 => {
                let p = rng.random_range(0..=len - 4);
                let v = u32::from_le_bytes(data[p..p + 4].try_into().unwrap_or([0; 4]));
                let d = rng.random_range(1..=35u32);
                let v = if rng.random() { v.wrapping_add(d) } else { v.wrapping_sub(d) };
                data[p..p + 4].copy_from_slice(&v.to_le_bytes());
            }
            5 if len > 1 => {
                let p = pos(rng, len);
                let n = rng.random_range(1..=(len - p).min(512));
                data.drain(p..p + n);
            }
            6 if len > 0 => {
                let p = pos(rng, len);
                let n = rng.random_range(1..=(len - p).min(512));
                let block = data[p..p + n].to_vec();
                let at = pos(rng, len);
                data.splice(at..at, block);
            }
            7 if len > 0 => data.truncate(pos(rng, len)),
            8 => {
                // Splice: this input's head, another seed's tail.
                let other = &self.corpus[rng.random_range(0..self.corpus.len())];
                if !other.is_empty() {
                    let cut = pos(rng, len.min(other.len()));
                    data.truncate(cut);
                    data.extend_from_slice(&other[cut.min(other.len())..]);
                }
            }
            9 if !self.dictionary.is_empty() => {
                let token = self.dictionary[rng.random_range(0..self.dictionary.len())];
                let at = pos(rng, len);
                if rng.random() || at + token.len() > len {
                    data.splice(at..at, token.iter().copied());
                } else {
                    data[at..at + token.len()].copy_from_slice(token);
                }
            }
            _ => {
                let p = pos(rng, len);
                let n = rng.random_range(1..=16);
                data.splice(p..p, (0..n).map(|_| rng.random::<u8>()));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_depends_only_on_the_seed_and_its_number() {
        let corpus = vec![b"teacher_1:\n  ros__parameters:\n    kp: 1.0\n".to_vec(), vec![0u8; 64]];
        let a = Mutator::new(&corpus, &[b": "], 7);
        let b = Mutator::new(&corpus, &[b": "], 7);
        assert_eq!(a.input(0), corpus[0], "the corpus comes first, unchanged");
        for i in [2, 3, 1000, 123_456] {
            assert_eq!(a.input(i), b.input(i));
        }
        assert_ne!(a.input(5), Mutator::new(&corpus, &[b": "], 8).input(5));
        let changed = (2..200).filter(|i| !corpus.contains(&a.input(*i))).count();
        assert!(changed > 150, "{changed} of 198 inputs differ from every seed");
    }
}
