//! Complex numbers serialise as `{"re": .., "im": ..}` in the report.

use num_complex::Complex64;
use serde::ser::SerializeSeq;
use serde::{Serialize, Serializer};

#[derive(Serialize)]
struct ReIm {
    re: f64,
    im: f64,
}

/// One complex number as `{"re", "im"}`.
pub(crate) fn one<S: Serializer>(z: &Complex64, s: S) -> Result<S::Ok, S::Error> {
    ReIm { re: z.re, im: z.im }.serialize(s)
}

/// A list of complex numbers, each as `{"re", "im"}`.
pub(crate) fn many<S: Serializer>(zs: &[Complex64], s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(zs.len()))?;
    for z in zs {
        seq.serialize_element(&ReIm { re: z.re, im: z.im })?;
    }
    seq.end()
}
