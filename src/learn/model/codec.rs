//! Little-endian binary writing and bounds-checked reading: the primitive
//! layer of the model file. A read past the end names what was being read,
//! and so does a number that is not finite: nothing a model stores is NaN
//! or infinite (but a recorded objective, [`Reader::f64_or_nan`]), so a
//! crafted one is refused here rather than giving confident, wrong estimates.

/// Appends values to a byte buffer.
#[derive(Debug, Default)]
pub struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bytes(&mut self, v: &[u8]) {
        self.usize(v.len());
        self.buf.extend_from_slice(v);
    }
    pub fn str(&mut self, v: &str) {
        self.bytes(v.as_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.usize(v.len());
        self.buf.reserve(8 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
    pub fn f32s(&mut self, v: &[f32]) {
        self.usize(v.len());
        self.buf.reserve(4 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
    pub fn u64s(&mut self, v: &[u64]) {
        self.usize(v.len());
        self.buf.reserve(8 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// Refuses value `i` of `what` unless `ok`.
fn finite(what: &str, i: usize, ok: bool, v: f64) -> ReadResult<()> {
    if ok {
        Ok(())
    } else {
        Err(format!("{what}: value {i} is {v}, not a finite number"))
    }
}

/// Reads values from a byte slice; errors are plain messages the model
/// loader wraps with the file and section.
#[derive(Debug)]
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

pub type ReadResult<T> = Result<T, String>;

impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    pub fn is_done(&self) -> bool {
        self.pos == self.data.len()
    }

    fn take(&mut self, n: usize, what: &str) -> ReadResult<&'a [u8]> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.data.len())
            .ok_or_else(|| {
                format!(
                    "{what}: needs {n} bytes at offset {}, only {} left",
                    self.pos,
                    self.data.len() - self.pos
                )
            })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    pub fn u8(&mut self, what: &str) -> ReadResult<u8> {
        Ok(self.take(1, what)?[0])
    }
    pub fn u32(&mut self, what: &str) -> ReadResult<u32> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    pub fn u64(&mut self, what: &str) -> ReadResult<u64> {
        Ok(u64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    /// A length or count, refused when larger than the bytes left could hold.
    pub fn usize(&mut self, what: &str) -> ReadResult<usize> {
        let v = self.u64(what)?;
        usize::try_from(v)
            .ok()
            .filter(|&v| v <= self.data.len())
            .ok_or_else(|| format!("{what}: implausible size {v}"))
    }
    pub fn f64(&mut self, what: &str) -> ReadResult<f64> {
        let v = self.f64_or_nan(what)?;
        finite(what, 0, v.is_finite(), v)?;
        Ok(v)
    }
    /// A number that may be NaN (an objective never evaluated) or infinite.
    pub fn f64_or_nan(&mut self, what: &str) -> ReadResult<f64> {
        Ok(f64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    pub fn bytes(&mut self, what: &str) -> ReadResult<&'a [u8]> {
        let n = self.usize(what)?;
        self.take(n, what)
    }
    pub fn str(&mut self, what: &str) -> ReadResult<String> {
        let b = self.bytes(what)?;
        String::from_utf8(b.to_vec()).map_err(|_| format!("{what}: not UTF-8 text"))
    }
    pub fn f64s(&mut self, what: &str) -> ReadResult<Vec<f64>> {
        let n = self.usize(what)?;
        let b = self.take(
            n.checked_mul(8)
                .ok_or_else(|| format!("{what}: implausible size {n}"))?,
            what,
        )?;
        let v: Vec<f64> = b
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            finite(what, i, false, v[i])?;
        }
        Ok(v)
    }
    pub fn f32s(&mut self, what: &str) -> ReadResult<Vec<f32>> {
        let n = self.usize(what)?;
        let b = self.take(
            n.checked_mul(4)
                .ok_or_else(|| format!("{what}: implausible size {n}"))?,
            what,
        )?;
        let v: Vec<f32> = b
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            finite(what, i, false, f64::from(v[i]))?;
        }
        Ok(v)
    }
    pub fn u64s(&mut self, what: &str) -> ReadResult<Vec<u64>> {
        let n = self.usize(what)?;
        let b = self.take(
            n.checked_mul(8)
                .ok_or_else(|| format!("{what}: implausible size {n}"))?,
            what,
        )?;
        Ok(b.chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }
}
