//! mirrorball's zlib encoder for the ZIP blocks of the EXR files it writes (RFC 1950 and 1951).
//!
//! The blocks of a float environment map are mostly bytes with no pattern (the low bits of the
//! samples) broken by runs that repeat every few bytes (flat areas, where every sample is the
//! same). The encoder is made for that:
//!
//! - matches are found greedily through a hash table of the last place of every 4-byte
//!   sequence, with no chains; a match is taken as long as it goes (up to 258 bytes);
//! - where matches stop coming, it looks at fewer places, one more byte skipped for every 8
//!   places in a row that gave none, and back to every place at the next match;
//! - the whole input is one block with Huffman codes of its own (deflate's "dynamic" block),
//!   made from the exact counts of its lengths and distances and the counts of the literals
//!   at one place in four, or a stored block where that would be shorter.
//!
//! Its output is in the order of its input and depends on nothing else, so a file is the same
//! whatever the thread count. Every output is a valid zlib stream (checked against zlib-rs's
//! inflate in the tests, and against OpenEXR's reader in tests/openexr.rs).

/// A deflate block's longest match and farthest distance.
const MAX_MATCH: usize = 258;
const WINDOW: usize = 32768;
/// The shortest match looked for: the hash covers 4 bytes.
const MIN_MATCH: usize = 4;
/// The hash table's size: 8,192 places (32 KiB, within the first-level cache).
const HASH_BITS: u32 = 13;
/// One more byte skipped for every `2^SKIP` places in a row that gave no match.
const SKIP: u32 = 3;
/// The longest input: its places plus the window fit in 32 bits.
const MAX_INPUT: usize = u32::MAX as usize - WINDOW - 1;

/// Length codes 257..=285: the first length of each and its extra bits.
const LENGTH_BASE: [u16; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131,
    163, 195, 227, 258,
];
const LENGTH_EXTRA: [u8; 29] = [
    0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
];
/// Distance codes 0..=29: the first distance of each and its extra bits.
const DIST_BASE: [u16; 30] = [
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537,
    2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577,
];
const DIST_EXTRA: [u8; 30] = [
    0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13,
    13,
];
/// The order in which the code lengths of the code-length alphabet are sent.
const CLEN_ORDER: [usize; 19] = [
    16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15,
];

/// The length code (0..29, for symbols 257..) of each match length 3..=258.
const fn length_codes() -> [u8; 259] {
    let mut t = [0u8; 259];
    let mut code = 0;
    let mut len = 3;
    while len <= 258 {
        while code + 1 < 29 && LENGTH_BASE[code + 1] as usize <= len {
            code += 1;
        }
        t[len] = code as u8;
        len += 1;
    }
    t
}
const LENGTH_CODE: [u8; 259] = length_codes();

/// The distance code of a distance 1..=32768.
#[inline]
fn dist_code(d: usize) -> usize {
    if d <= 4 {
        d - 1
    } else {
        let x = (d - 1) as u32;
        let k = 31 - x.leading_zeros();
        (2 * k + ((x >> (k - 1)) & 1)) as usize
    }
}

/// A run of literals followed by a match (`len` 0 for none: the end of the input).
#[derive(Clone, Copy)]
struct Seq {
    start: u32,
    literals: u32,
    len: u16,
    dist: u16,
}

/// Buffers kept from one call to the next.
#[derive(Default)]
pub struct Scratch {
    head: Vec<u32>,
    seqs: Vec<Seq>,
}

/// Appends the zlib stream of `input` to `out`.
pub fn zlib(input: &[u8], out: &mut Vec<u8>, scratch: &mut Scratch) {
    // CMF: deflate with a 32 KiB window; FLG: the fastest level, the check bits
    out.extend_from_slice(&[0x78, 0x01]);
    let start = out.len();
    if input.len() > MAX_INPUT || !dynamic_block(input, out, scratch) {
        out.truncate(start);
        store(input, out);
    }
    out.extend_from_slice(&simd_adler32::adler32(&input).to_be_bytes());
}

/// Appends `input` as one block with codes of its own, or returns false (with some bytes
/// appended) where a stored block would be no longer.
fn dynamic_block(input: &[u8], out: &mut Vec<u8>, scratch: &mut Scratch) -> bool {
    let seqs = find_matches(input, scratch);
    let (mut lit, mut dist) = ([0u32; 286], [0u32; 30]);
    count(input, seqs, &mut lit, &mut dist);
    let mut ll = lengths(&lit, 15);
    let mut dl = lengths(&dist, 15);
    complete(&mut ll);
    complete(&mut dl);
    let header = Header::new(&ll, &dl);
    let mut bits = 3 + header.bits;
    for (s, &f) in lit.iter().enumerate() {
        let extra = if s > 256 {
            LENGTH_EXTRA[s - 257] as u64
        } else {
            0
        };
        bits += f as u64 * (ll[s] as u64 + extra);
    }
    for (s, &f) in dist.iter().enumerate() {
        bits += f as u64 * (dl[s] as u64 + DIST_EXTRA[s] as u64);
    }
    let stored = input.len() as u64 * 8 + 40 * (input.len() as u64 / 65535 + 1);
    if bits >= stored {
        return false;
    }
    let start = out.len();
    out.reserve((bits as usize).div_ceil(8) + 16);
    let mut w = BitWriter {
        out: &mut *out,
        buf: 0,
        n: 0,
    };
    w.put(0b101, 3); // the last block, dynamic codes
    header.write(&mut w);
    let lc = codes(&ll);
    let dc = codes(&dl);
    for s in seqs {
        let literals = &input[s.start as usize..(s.start + s.literals) as usize];
        let mut pairs = literals.chunks_exact(2);
        for p in &mut pairs {
            let (a, b) = (lc[p[0] as usize], lc[p[1] as usize]);
            w.put2(a, b);
        }
        for &b in pairs.remainder() {
            let c = lc[b as usize];
            w.put(c.0 as u64, c.1 as u32);
        }
        if s.len > 0 {
            let code = LENGTH_CODE[s.len as usize] as usize;
            let c = lc[257 + code];
            let extra = (s.len - LENGTH_BASE[code]) as u64;
            w.put(
                c.0 as u64 | extra << c.1,
                c.1 as u32 + LENGTH_EXTRA[code] as u32,
            );
            let d = dist_code(s.dist as usize);
            let c = dc[d];
            let extra = (s.dist - DIST_BASE[d]) as u64;
            w.put(c.0 as u64 | extra << c.1, c.1 as u32 + DIST_EXTRA[d] as u32);
        }
    }
    let c = lc[256];
    w.put(c.0 as u64, c.1 as u32);
    w.finish();
    // the literals' frequencies were sampled, so the block can come out a little longer
    // than its estimate: it is stored where it is no shorter than that
    ((out.len() - start) as u64) * 8 < stored
}

/// Stored blocks of at most 65,535 bytes.
fn store(input: &[u8], out: &mut Vec<u8>) {
    let mut blocks = input.chunks(65535).peekable();
    if blocks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    while let Some(b) = blocks.next() {
        out.push(u8::from(blocks.peek().is_none()));
        let n = b.len() as u16;
        out.extend_from_slice(&n.to_le_bytes());
        out.extend_from_slice(&(!n).to_le_bytes());
        out.extend_from_slice(b);
    }
}

#[inline]
fn read4(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes(b[i..i + 4].try_into().expect("4 bytes"))
}

/// How many bytes `a` and `b` have in common from their starts, at most `max`.
#[inline]
fn common(a: &[u8], b: &[u8], max: usize) -> usize {
    let mut n = 0;
    while n + 8 <= max {
        let x = u64::from_le_bytes(a[n..n + 8].try_into().expect("8"))
            ^ u64::from_le_bytes(b[n..n + 8].try_into().expect("8"));
        if x != 0 {
            return n + (x.trailing_zeros() / 8) as usize;
        }
        n += 8;
    }
    while n < max && a[n] == b[n] {
        n += 1;
    }
    n
}

/// The input as runs of literals and matches (see the module notes).
fn find_matches<'s>(input: &[u8], scratch: &'s mut Scratch) -> &'s [Seq] {
    let Scratch { head, seqs } = scratch;
    head.clear();
    head.resize(1 << HASH_BITS, 0);
    seqs.clear();
    let n = input.len();
    let hash = |v: u32| (v.wrapping_mul(0x9e37_79b1) >> (32 - HASH_BITS)) as usize;
    // places are kept plus `FAR`, so that an empty entry (0) lies beyond the window
    const FAR: usize = WINDOW + 1;
    let (mut i, mut start, mut misses) = (0usize, 0usize, 0usize);
    while i + MIN_MATCH <= n {
        let v = read4(input, i);
        let h = hash(v);
        let dist = i + FAR - head[h] as usize;
        head[h] = (i + FAR) as u32;
        if dist <= WINDOW && read4(input, i - dist) == v {
            let c = i - dist;
            let max = MAX_MATCH.min(n - i);
            let len = MIN_MATCH
                + common(
                    &input[c + MIN_MATCH..],
                    &input[i + MIN_MATCH..],
                    max - MIN_MATCH,
                );
            seqs.push(Seq {
                start: start as u32,
                literals: (i - start) as u32,
                len: len as u16,
                dist: dist as u16,
            });
            i += len;
            start = i;
            misses = 0;
            // the place just before the next one, so that a run goes on being found
            if i + 2 <= n {
                head[hash(read4(input, i - 2))] = (i - 2 + FAR) as u32;
            }
        } else {
            misses += 1;
            i += 1 + (misses >> SKIP);
        }
    }
    seqs.push(Seq {
        start: start as u32,
        literals: (n - start) as u32,
        len: 0,
        dist: 0,
    });
    seqs
}

/// Literals counted: those at one place in this many.
const SAMPLE: usize = 4;

/// The frequencies of the literal/length and distance symbols (the end of block once). The
/// lengths and distances are counted exactly; the literals at one place in [`SAMPLE`], scaled
/// up, plus one of each byte, so that every byte has a code.
fn count(input: &[u8], seqs: &[Seq], lit: &mut [u32; 286], dist: &mut [u32; 30]) {
    // four tables, so that runs of one byte do not wait on one counter
    let mut t = [[0u32; 256]; 4];
    for s in seqs {
        // the literals at places that are multiples of SAMPLE
        let (start, end) = (s.start as usize, (s.start + s.literals) as usize);
        let first = start.next_multiple_of(SAMPLE);
        if first < end {
            let mut q = input[first..end].chunks(SAMPLE * 4);
            for c in &mut q {
                for (k, b) in c.iter().step_by(SAMPLE).enumerate() {
                    t[k][*b as usize] += 1;
                }
            }
        }
        if s.len > 0 {
            lit[257 + LENGTH_CODE[s.len as usize] as usize] += 1;
            dist[dist_code(s.dist as usize)] += 1;
        }
    }
    for (b, f) in lit.iter_mut().take(256).enumerate() {
        *f = (t[0][b] + t[1][b] + t[2][b] + t[3][b]) * SAMPLE as u32 + 1;
    }
    lit[256] = 1;
}

/// Huffman code lengths of at most `max` bits for symbols of frequencies `freq` (0 for
/// symbols that do not occur).
fn lengths(freq: &[u32], max: u32) -> Vec<u8> {
    let mut len = vec![0u8; freq.len()];
    let mut used: Vec<(u32, usize)> = (0..freq.len())
        .filter(|&s| freq[s] > 0)
        .map(|s| (freq[s], s))
        .collect();
    if used.len() <= 1 {
        if let Some(&(_, s)) = used.first() {
            len[s] = 1;
        }
        return len;
    }
    used.sort_unstable();
    // the two-queue method: leaves in order of weight, merged nodes in the order made
    let m = used.len();
    let mut weight: Vec<u64> = used.iter().map(|&(f, _)| f as u64).collect();
    let mut parent = vec![0usize; 2 * m - 1];
    let (mut leaf, mut node) = (0usize, m);
    let mut pick = |weight: &Vec<u64>, made: usize| {
        if leaf < m && (node >= made || weight[leaf] <= weight[node]) {
            leaf += 1;
            leaf - 1
        } else {
            node += 1;
            node - 1
        }
    };
    for made in m..2 * m - 1 {
        let a = pick(&weight, made);
        let b = pick(&weight, made);
        weight.push(weight[a] + weight[b]);
        parent[a] = made;
        parent[b] = made;
    }
    // depths from the root down (a node's parent is made after it)
    let mut depth = vec![0u32; 2 * m - 1];
    for k in (0..2 * m - 2).rev() {
        depth[k] = depth[parent[k]] + 1;
    }
    // how many codes of each length, the longest put at `max`, then the sum of 2^-length
    // brought back to 1 by moving codes down
    let mut per = vec![0u32; max as usize + 1];
    for &d in &depth[..m] {
        per[d.min(max) as usize] += 1;
    }
    let mut total: u64 = (1..=max as usize)
        .map(|l| (per[l] as u64) << (max as usize - l))
        .sum();
    while total > 1 << max {
        per[max as usize] -= 1;
        if let Some(l) = (1..max as usize).rev().find(|&l| per[l] > 0) {
            per[l] -= 1;
            per[l + 1] += 2;
        }
        total -= 1;
    }
    // the most frequent symbols get the shortest codes
    let mut symbols = used.iter().rev().map(|&(_, s)| s);
    for (l, &count) in per.iter().enumerate().skip(1) {
        for _ in 0..count {
            len[symbols.next().expect("one length a symbol")] = l as u8;
        }
    }
    len
}

/// Makes a code of fewer than two symbols one of two codes of length 1, as decoders expect.
fn complete(len: &mut [u8]) {
    match len.iter().filter(|&&l| l > 0).count() {
        0 => {
            len[0] = 1;
            len[1] = 1;
        }
        1 => {
            let other = if len[0] == 0 { 0 } else { 1 };
            len[other] = 1;
        }
        _ => {}
    }
}

/// The canonical codes of `len`, bits reversed for writing, with their lengths.
fn codes(len: &[u8]) -> Vec<(u16, u8)> {
    let mut per = [0u16; 16];
    for &l in len {
        per[l as usize] += 1;
    }
    per[0] = 0;
    let mut next = [0u16; 16];
    let mut code = 0u16;
    for l in 1..16 {
        code = (code + per[l - 1]) << 1;
        next[l] = code;
    }
    len.iter()
        .map(|&l| {
            if l == 0 {
                return (0, 0);
            }
            let c = next[l as usize];
            next[l as usize] += 1;
            (c.reverse_bits() >> (16 - l), l)
        })
        .collect()
}

/// The code lengths of a dynamic block, run-length coded.
struct Header {
    hlit: usize,
    hdist: usize,
    hclen: usize,
    /// Code-length symbols with their extra bits.
    symbols: Vec<(u8, u8)>,
    clen: Vec<u8>,
    bits: u64,
}

impl Header {
    fn new(ll: &[u8], dl: &[u8]) -> Self {
        let hlit = 257.max(ll.iter().rposition(|&l| l > 0).map_or(0, |p| p + 1));
        let hdist = 1.max(dl.iter().rposition(|&l| l > 0).map_or(0, |p| p + 1));
        let all: Vec<u8> = ll[..hlit].iter().chain(&dl[..hdist]).copied().collect();
        let mut symbols = Vec::new();
        let mut i = 0;
        while i < all.len() {
            let v = all[i];
            let run = all[i..].iter().take_while(|&&x| x == v).count();
            if v == 0 && run >= 11 {
                let r = run.min(138);
                symbols.push((18, (r - 11) as u8));
                i += r;
            } else if v == 0 && run >= 3 {
                let r = run.min(10);
                symbols.push((17, (r - 3) as u8));
                i += r;
            } else if v != 0 && run >= 4 {
                symbols.push((v, 0));
                let r = (run - 1).min(6);
                symbols.push((16, (r - 3) as u8));
                i += 1 + r;
            } else {
                symbols.push((v, 0));
                i += 1;
            }
        }
        let mut freq = [0u32; 19];
        for &(s, _) in &symbols {
            freq[s as usize] += 1;
        }
        let mut clen = lengths(&freq, 7);
        complete(&mut clen);
        let hclen = 4.max(
            CLEN_ORDER
                .iter()
                .rposition(|&s| clen[s] > 0)
                .map_or(0, |p| p + 1),
        );
        let bits = 14
            + 3 * hclen as u64
            + symbols
                .iter()
                .map(|&(s, _)| (clen[s as usize] as u32 + clen_extra(s)) as u64)
                .sum::<u64>();
        Header {
            hlit,
            hdist,
            hclen,
            symbols,
            clen,
            bits,
        }
    }

    fn write(&self, w: &mut BitWriter<'_>) {
        w.put((self.hlit - 257) as u64, 5);
        w.put((self.hdist - 1) as u64, 5);
        w.put((self.hclen - 4) as u64, 4);
        for &s in &CLEN_ORDER[..self.hclen] {
            w.put(self.clen[s] as u64, 3);
        }
        let c = codes(&self.clen);
        for &(s, e) in &self.symbols {
            let (code, l) = c[s as usize];
            w.put(code as u64 | (e as u64) << l, l as u32 + clen_extra(s));
        }
    }
}

/// The extra bits after a code-length symbol: the repeat counts of 16, 17 and 18.
fn clen_extra(s: u8) -> u32 {
    match s {
        16 => 2,
        17 => 3,
        18 => 7,
        _ => 0,
    }
}

/// Bits written least significant first.
struct BitWriter<'a> {
    out: &'a mut Vec<u8>,
    buf: u64,
    n: u32,
}

impl BitWriter<'_> {
    /// Writes the `count` (at most 32) low bits of `bits`.
    #[inline]
    fn put(&mut self, bits: u64, count: u32) {
        self.buf |= bits << self.n;
        self.n += count;
        if self.n >= 32 {
            self.flush();
        }
    }

    /// Writes two codes of at most 15 bits.
    #[inline]
    fn put2(&mut self, a: (u16, u8), b: (u16, u8)) {
        self.buf |= (a.0 as u64) << self.n;
        self.n += a.1 as u32;
        self.buf |= (b.0 as u64) << self.n;
        self.n += b.1 as u32;
        if self.n >= 32 {
            self.flush();
        }
    }

    #[inline]
    fn flush(&mut self) {
        self.out.extend_from_slice(&(self.buf as u32).to_le_bytes());
        self.buf >>= 32;
        self.n -= 32;
    }

    /// Writes what is left, padded to a byte.
    fn finish(mut self) {
        while self.n > 0 {
            self.out.push(self.buf as u8);
            self.buf >>= 8;
            self.n = self.n.saturating_sub(8);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn inflate(z: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        flate2::read::ZlibDecoder::new(z)
            .read_to_end(&mut out)
            .expect("a valid zlib stream");
        out
    }

    fn round_trip(input: &[u8]) -> usize {
        let mut z = Vec::new();
        zlib(input, &mut z, &mut Scratch::default());
        assert_eq!(inflate(&z), input, "{} bytes", input.len());
        z.len()
    }

    fn noise(n: usize, seed: u64) -> Vec<u8> {
        mirrorball_testkit::Rng::new(seed).bytes(n)
    }

    #[test]
    fn every_kind_of_input_inflates_back() {
        for n in [0usize, 1, 2, 3, 4, 5, 7, 8, 9, 100, 65535, 65536, 200_000] {
            round_trip(&noise(n, 1 + n as u64));
            round_trip(&vec![0x80; n]);
            let periodic: Vec<u8> = (0..n).map(|i| [3u8, 250, 7][i % 3]).collect();
            round_trip(&periodic);
        }
        // noise broken by runs, repeats far back in the window and just past it
        let mut mixed = noise(40_000, 7);
        mixed.extend(vec![0x80; 5_000]);
        mixed.extend(noise(10_000, 9));
        let again = mixed[100..30_100].to_vec();
        mixed.extend(&again);
        mixed.extend(noise(33_000, 11));
        mixed.extend(&again[..1000]);
        round_trip(&mixed);
        // skewed bytes: codes of many lengths, some longer than 15 before limiting
        let mut fib = Vec::new();
        let (mut a, mut b) = (1usize, 1usize);
        for s in 0..25u8 {
            fib.extend(std::iter::repeat_n(s, a));
            (a, b) = (b, a + b);
        }
        let mut x = 5u64;
        for i in (1..fib.len()).rev() {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            fib.swap(i, (x >> 33) as usize % (i + 1));
        }
        round_trip(&fib);
    }

    #[test]
    fn random_mixes_of_noise_runs_and_copies_inflate_back() {
        let mut rng = mirrorball_testkit::Rng::new(0x1234_5678_9abc_def1);
        let mut next = |m: usize| (rng.next_u64() >> 11) as usize % m;
        for _ in 0..40 {
            let mut input: Vec<u8> = Vec::new();
            let target = 1 + next(150_000);
            while input.len() < target {
                let len = 1 + next(700);
                match next(3) {
                    0 => input.extend(noise(len, 1 + next(1 << 30) as u64)),
                    1 => input.extend(std::iter::repeat_n(next(256) as u8, len)),
                    _ if !input.is_empty() => {
                        // a copy from up to 40,000 bytes back, overlapping itself when near
                        let from = input.len() - 1 - next(input.len().min(40_000));
                        for k in 0..len {
                            input.push(input[from + k]);
                        }
                    }
                    _ => {}
                }
            }
            round_trip(&input);
        }
    }

    #[test]
    fn runs_shrink_and_noise_is_stored_at_its_size() {
        assert!(round_trip(&vec![0x80; 100_000]) < 1_000);
        let n = 100_000;
        let z = round_trip(&noise(n, 3));
        assert!(z <= n + 20, "{z}");
    }

    #[test]
    fn code_lengths_are_limited_and_complete() {
        let freq: Vec<u32> = (0..30).map(|k| 1u32 << k.min(29)).collect();
        let len = lengths(&freq, 15);
        assert!(len.iter().all(|&l| (1..=15).contains(&l)));
        let kraft: f64 = len.iter().map(|&l| 0.5f64.powi(l as i32)).sum();
        assert!((kraft - 1.0).abs() < 1e-12, "{kraft}");
    }

    #[test]
    fn distance_codes_match_their_table() {
        for d in 1..=WINDOW {
            let c = dist_code(d);
            assert!(DIST_BASE[c] as usize <= d);
            assert!(d < DIST_BASE[c] as usize + (1 << DIST_EXTRA[c]));
        }
        for (len, &c) in LENGTH_CODE.iter().enumerate().skip(3) {
            let c = c as usize;
            assert!(LENGTH_BASE[c] as usize <= len);
            assert!(len < LENGTH_BASE[c] as usize + (1 << LENGTH_EXTRA[c]) || len == 258);
        }
    }
}
