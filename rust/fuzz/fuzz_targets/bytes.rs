/// f64s read from fuzzer bytes, 8 at a time (any bit pattern: NaN, infinities, subnormals).
pub struct Floats<'a>(pub &'a [u8]);

impl Floats<'_> {
    pub fn next(&mut self) -> f64 {
        match self.0.split_first_chunk::<8>() {
            Some((head, rest)) => {
                self.0 = rest;
                f64::from_le_bytes(*head)
            }
            None => 0.0,
        }
    }

    pub fn array<const N: usize>(&mut self) -> [f64; N] {
        core::array::from_fn(|_| self.next())
    }
}
