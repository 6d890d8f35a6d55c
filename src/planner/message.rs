//! What a robot broadcasts about itself: its uncertainty disk, stamped and numbered.

use nalgebra::{Matrix2, Point2};

use super::step::RobotId;
use crate::error::{Error, Result};
use crate::geometry::Disk;

/// One robot's broadcast: where it is (a disk holding its true position with probability
/// `confidence` at time `stamp`), how sure it is (the position covariance), and how fast it
/// can move (so that a receiver can grow a stale disk, see [`DiskMessage::grown_radius`]).
///
/// Receivers keep only the newest message per robot by `sequence`; `stamp` is the sender's
/// clock in seconds (any epoch shared by the team, up to a bounded skew).
///
/// ```
/// use coverage_control::planner::DiskMessage;
/// use nalgebra::{Matrix2, Point2};
///
/// let m = DiskMessage {
///     robot: 3,
///     sequence: 17,
///     stamp: 12.5,
///     center: Point2::new(1.0, 2.0),
///     radius: 0.3,
///     confidence: 0.99,
///     position_covariance: Matrix2::identity() * 0.01,
///     max_speed: 0.5,
/// };
/// m.validate()?;
/// // Half a second later, with a 20 ms clock-skew bound, the disk is 0.26 m wider.
/// assert!((m.grown_radius(13.0, 0.02)? - 0.56).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
///
/// With the `serde` feature the message derives `Serialize` and `Deserialize` (for any serde
/// format) and has a compact binary encoding of its own, `to_bytes` and `from_bytes`, which
/// is what the [`transport`](crate::transport) layer sends.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DiskMessage {
    /// The sender.
    pub robot: RobotId,
    /// Increases by one with every message the sender publishes.
    pub sequence: u64,
    /// When the disk held, on the sender's clock, seconds.
    pub stamp: f64,
    /// Centre of the disk (the position estimate), region units.
    pub center: Point2<f64>,
    /// Radius of the disk at `confidence`.
    pub radius: f64,
    /// Probability that the true position lay in the disk at `stamp`, in (0, 1).
    pub confidence: f64,
    /// Covariance of the position estimate (symmetric positive semi-definite).
    pub position_covariance: Matrix2<f64>,
    /// An upper bound on the sender's true speed (slip included), region units per second.
    pub max_speed: f64,
}

impl DiskMessage {
    /// Checks every field: finite values, `radius` ≥ 0, `confidence` in (0, 1), a symmetric
    /// positive semi-definite covariance, `max_speed` ≥ 0.
    ///
    /// # Errors
    /// [`Error::InvalidMessage`] naming the first field that is wrong.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, reason: String| Error::InvalidMessage {
            robot: self.robot,
            field: field.into(),
            reason,
        };
        if !self.stamp.is_finite() {
            return Err(bad("stamp", format!("{} is not finite", self.stamp)));
        }
        if !(self.center.x.is_finite() && self.center.y.is_finite()) {
            return Err(bad("center", format!("{} is not finite", self.center)));
        }
        if !(self.radius.is_finite() && self.radius >= 0.0) {
            return Err(bad(
                "radius",
                format!("{} is not a finite radius ≥ 0", self.radius),
            ));
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(bad(
                "confidence",
                format!("{} is not in (0, 1)", self.confidence),
            ));
        }
        let c = &self.position_covariance;
        let psd = c.iter().all(|v| v.is_finite())
            && c.m12 == c.m21
            && c.m11 >= 0.0
            && c.m22 >= 0.0
            && c.m11 * c.m22 - c.m12 * c.m21 >= -1e-12 * c.m11.max(c.m22).powi(2);
        if !psd {
            return Err(bad(
                "position_covariance",
                format!("{c} is not symmetric positive semi-definite"),
            ));
        }
        if !(self.max_speed.is_finite() && self.max_speed >= 0.0) {
            return Err(bad(
                "max_speed",
                format!("{} is not a finite speed ≥ 0", self.max_speed),
            ));
        }
        Ok(())
    }

    /// The disk as it was at `stamp`.
    ///
    /// # Errors
    /// As [`Disk::new`].
    pub fn disk(&self) -> Result<Disk> {
        Disk::new(self.center, self.radius)
    }

    /// The radius of a disk that still holds the sender at time `now` (receiver's clock):
    /// $r + v_{\max}\thinspace \max(0, \text{now} - \text{stamp} + \text{skew})$.
    ///
    /// If $p(t_0) \in D(c, r)$ and $|\dot p| \le v_{\max}$, then
    /// $|p(t) - c| \le |p(t_0) - c| + |p(t) - p(t_0)| \le r + v_{\max}(t - t_0)$ for $t \ge t_0$:
    /// the grown disk holds the true position whenever the original did, so it keeps the
    /// original's confidence. `skew` bounds how far the two clocks may disagree, so the true
    /// age is at most `now − stamp + skew`. A message from the future (negative age after the
    /// skew) is not shrunk.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::Negative`] for a bad `now` or `skew`.
    pub fn grown_radius(&self, now: f64, skew: f64) -> Result<f64> {
        crate::error::ensure_finite("now", now)?;
        crate::error::ensure_non_negative("clock skew bound", skew)?;
        let age = (now - self.stamp + skew).max(0.0);
        Ok(self.radius + self.max_speed * age)
    }
}

/// The version byte that starts every encoding written by [`DiskMessage::to_bytes`].
#[cfg(feature = "serde")]
const WIRE_VERSION: u8 = 1;

/// What goes on the wire after the version byte: plain arrays, the covariance as its three
/// distinct entries, in the field order documented on [`DiskMessage::to_bytes`].
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
struct WireV1 {
    robot: RobotId,
    sequence: u64,
    stamp: f64,
    center: [f64; 2],
    radius: f64,
    confidence: f64,
    /// xx, xy, yy.
    covariance: [f64; 3],
    max_speed: f64,
}

#[cfg(feature = "serde")]
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl DiskMessage {
    /// The largest encoding [`to_bytes`](DiskMessage::to_bytes) can produce, in bytes.
    pub const MAX_ENCODED_LEN: usize = 1 + 5 + 10 + 9 * 8;

    /// Encodes the message compactly: a version byte, then the fields in [postcard]'s format.
    ///
    /// | field | encoding | bytes |
    /// |---|---|---|
    /// | version | `1`, one byte | 1 |
    /// | `robot` | unsigned LEB128 varint (u32) | 1–5 |
    /// | `sequence` | unsigned LEB128 varint (u64) | 1–10 |
    /// | `stamp` | f64, IEEE 754 little-endian | 8 |
    /// | `center` | x, y: two f64 | 16 |
    /// | `radius` | f64 | 8 |
    /// | `confidence` | f64 | 8 |
    /// | `position_covariance` | xx, xy, yy: three f64 (symmetric, so yx is not sent) | 24 |
    /// | `max_speed` | f64 | 8 |
    ///
    /// So 75 bytes for a robot id and a sequence number below 128, and at most
    /// [`MAX_ENCODED_LEN`](DiskMessage::MAX_ENCODED_LEN) (88). Floats are sent bit for bit;
    /// the covariance's xy entry is `position_covariance.m12` (a valid message has
    /// m12 = m21). The message is not validated here: [`from_bytes`](DiskMessage::from_bytes)
    /// does that on the receiving side.
    ///
    /// [postcard]: https://postcard.jamesmunns.com/wire-format
    ///
    /// ```
    /// use coverage_control::planner::DiskMessage;
    /// use nalgebra::{Matrix2, Point2};
    ///
    /// let m = DiskMessage {
    ///     robot: 3,
    ///     sequence: 17,
    ///     stamp: 12.5,
    ///     center: Point2::new(1.0, 2.0),
    ///     radius: 0.3,
    ///     confidence: 0.99,
    ///     position_covariance: Matrix2::new(0.01, 0.002, 0.002, 0.02),
    ///     max_speed: 0.5,
    /// };
    /// let bytes = m.to_bytes();
    /// assert_eq!(bytes.len(), 75);
    /// assert_eq!(DiskMessage::from_bytes(&bytes)?, m);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn to_bytes(&self) -> Vec<u8> {
        let c = &self.position_covariance;
        let wire = WireV1 {
            robot: self.robot,
            sequence: self.sequence,
            stamp: self.stamp,
            center: [self.center.x, self.center.y],
            radius: self.radius,
            confidence: self.confidence,
            covariance: [c.m11, c.m12, c.m22],
            max_speed: self.max_speed,
        };
        let mut out = Vec::with_capacity(Self::MAX_ENCODED_LEN);
        out.push(WIRE_VERSION);
        // Serialising plain integers and floats into a growable vector cannot fail.
        match postcard::to_extend(&wire, out) {
            Ok(out) => out,
            Err(_) => unreachable!("postcard cannot fail to encode integers and floats into a Vec"),
        }
    }

    /// Decodes bytes written by [`to_bytes`](DiskMessage::to_bytes) and validates the message.
    ///
    /// Any input is safe: bad bytes give an error, never a panic.
    ///
    /// # Errors
    /// - [`Error::Decode`] for empty input, an unknown version byte, a truncated encoding,
    ///   bytes left over after the message, or a malformed field (an over-long varint, a
    ///   robot id beyond `u32`).
    /// - [`Error::InvalidMessage`] if the decoded message fails
    ///   [`validate`](DiskMessage::validate) (a NaN field, a confidence outside (0, 1), …).
    pub fn from_bytes(bytes: &[u8]) -> Result<DiskMessage> {
        let decode = |reason: String| Error::Decode {
            what: "DiskMessage".into(),
            reason,
        };
        let (&version, body) = bytes
            .split_first()
            .ok_or_else(|| decode("truncated: no bytes".into()))?;
        if version != WIRE_VERSION {
            return Err(decode(format!(
                "unknown version {version} (this build reads version {WIRE_VERSION})"
            )));
        }
        let (wire, rest) = postcard::take_from_bytes::<WireV1>(body).map_err(|e| match e {
            postcard::Error::DeserializeUnexpectedEnd => {
                decode(format!("truncated: {} bytes is too short", bytes.len()))
            }
            e => decode(format!("malformed: {e}")),
        })?;
        if !rest.is_empty() {
            return Err(decode(format!(
                "{} trailing bytes after the message",
                rest.len()
            )));
        }
        let [xx, xy, yy] = wire.covariance;
        let message = DiskMessage {
            robot: wire.robot,
            sequence: wire.sequence,
            stamp: wire.stamp,
            center: Point2::new(wire.center[0], wire.center[1]),
            radius: wire.radius,
            confidence: wire.confidence,
            position_covariance: Matrix2::new(xx, xy, xy, yy),
            max_speed: wire.max_speed,
        };
        message.validate()?;
        Ok(message)
    }
}

#[cfg(all(test, feature = "serde"))]
mod wire_tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, RngExt, SeedableRng};

    fn sample() -> DiskMessage {
        DiskMessage {
            robot: 3,
            sequence: 17,
            stamp: 12.5,
            center: Point2::new(1.0, -2.0),
            radius: 0.3,
            confidence: 0.99,
            position_covariance: Matrix2::new(0.01, -0.002, -0.002, 0.02),
            max_speed: 0.5,
        }
    }

    fn is_decode(e: &Error, needle: &str) -> bool {
        matches!(e, Error::Decode { what, reason } if what == "DiskMessage" && reason.contains(needle))
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let mut rng = StdRng::seed_from_u64(11);
        let mut messages = vec![
            sample(),
            DiskMessage {
                robot: u32::MAX,
                sequence: u64::MAX,
                ..sample()
            },
            DiskMessage {
                robot: 0,
                sequence: 0,
                stamp: -0.0,
                radius: 0.0,
                confidence: f64::MIN_POSITIVE,
                position_covariance: Matrix2::zeros(),
                max_speed: 0.0,
                ..sample()
            },
        ];
        for _ in 0..1000 {
            let (a, b, r) = (
                rng.random_range(0.0..1.0),
                rng.random_range(0.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            messages.push(DiskMessage {
                robot: rng.random(),
                sequence: rng.random(),
                stamp: rng.random_range(-1e9..1e9),
                center: Point2::new(rng.random_range(-1e3..1e3), rng.random_range(-1e3..1e3)),
                radius: rng.random_range(0.0..10.0),
                confidence: rng.random_range(1e-9..1.0),
                // PSD by construction: [[a², rab], [rab, b²]] with |r| ≤ 1.
                position_covariance: Matrix2::new(a * a, r * a * b, r * a * b, b * b),
                max_speed: rng.random_range(0.0..5.0),
            });
        }
        for m in messages {
            m.validate().unwrap();
            let bytes = m.to_bytes();
            assert_eq!(bytes[0], 1);
            assert!(bytes.len() >= 75 && bytes.len() <= DiskMessage::MAX_ENCODED_LEN);
            let back = DiskMessage::from_bytes(&bytes).unwrap();
            let bits = |m: &DiskMessage| {
                let c = &m.position_covariance;
                [
                    m.stamp,
                    m.center.x,
                    m.center.y,
                    m.radius,
                    m.confidence,
                    c.m11,
                    c.m12,
                    c.m21,
                    c.m22,
                    m.max_speed,
                ]
                .map(f64::to_bits)
            };
            assert_eq!((back.robot, back.sequence), (m.robot, m.sequence));
            assert_eq!(bits(&back), bits(&m));
        }
    }

    #[test]
    fn sizes() {
        assert_eq!(sample().to_bytes().len(), 75);
        let big = DiskMessage {
            robot: u32::MAX,
            sequence: u64::MAX,
            ..sample()
        };
        assert_eq!(big.to_bytes().len(), DiskMessage::MAX_ENCODED_LEN);
        assert_eq!(DiskMessage::MAX_ENCODED_LEN, 88);
    }

    #[test]
    fn layout_is_as_documented() {
        let bytes = sample().to_bytes();
        assert_eq!(&bytes[..3], &[1, 3, 17]);
        let f = |i: usize| f64::from_le_bytes(bytes[3 + 8 * i..11 + 8 * i].try_into().unwrap());
        assert_eq!(
            [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8)],
            [12.5, 1.0, -2.0, 0.3, 0.99, 0.01, -0.002, 0.02, 0.5]
        );
    }

    #[test]
    fn every_truncation_is_an_error() {
        for m in [
            sample(),
            DiskMessage {
                robot: u32::MAX,
                sequence: u64::MAX,
                ..sample()
            },
        ] {
            let bytes = m.to_bytes();
            for n in 0..bytes.len() {
                let e = DiskMessage::from_bytes(&bytes[..n]).unwrap_err();
                assert!(is_decode(&e, "truncated"), "{n} bytes: {e}");
            }
        }
    }

    #[test]
    fn wrong_version_and_trailing_bytes() {
        let mut bytes = sample().to_bytes();
        for v in [0u8, 2, 255] {
            bytes[0] = v;
            let e = DiskMessage::from_bytes(&bytes).unwrap_err();
            assert!(is_decode(&e, "unknown version"), "{e}");
        }
        bytes[0] = 1;
        bytes.push(0);
        let e = DiskMessage::from_bytes(&bytes).unwrap_err();
        assert!(is_decode(&e, "1 trailing bytes"), "{e}");
    }

    #[test]
    fn malformed_varints() {
        // A robot id that does not fit in u32, and a varint that never ends.
        let mut bytes = vec![1, 0xff, 0xff, 0xff, 0xff, 0x7f];
        bytes.extend_from_slice(&sample().to_bytes()[2..]);
        let e = DiskMessage::from_bytes(&bytes).unwrap_err();
        assert!(is_decode(&e, "malformed"), "{e}");
        let e = DiskMessage::from_bytes(&[
            1, 3, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
        ])
        .unwrap_err();
        assert!(is_decode(&e, "malformed"), "{e}");
    }

    #[test]
    fn invalid_fields_are_rejected() {
        type Spoil = fn(&mut DiskMessage);
        let cases: [(&str, Spoil); 8] = [
            ("stamp", |m| m.stamp = f64::NAN),
            ("center", |m| m.center.y = f64::NAN),
            ("radius", |m| m.radius = f64::NAN),
            ("radius", |m| m.radius = -1.0),
            ("confidence", |m| m.confidence = f64::NAN),
            ("confidence", |m| m.confidence = 1.0),
            ("position_covariance", |m| {
                m.position_covariance.m22 = f64::NAN
            }),
            ("max_speed", |m| m.max_speed = f64::INFINITY),
        ];
        for (field, spoil) in cases {
            let mut m = sample();
            spoil(&mut m);
            let e = DiskMessage::from_bytes(&m.to_bytes()).unwrap_err();
            assert!(
                matches!(&e, Error::InvalidMessage { robot: 3, field: f, .. } if f == field),
                "{field}: {e}"
            );
        }
    }

    #[test]
    fn random_bytes_never_panic() {
        let mut rng = StdRng::seed_from_u64(0x5eed);
        let valid = sample().to_bytes();
        let mut buf = Vec::new();
        let mut decoded = 0;
        for i in 0..100_000 {
            buf.clear();
            if i % 2 == 0 {
                // Pure noise, any length up to twice a message.
                let n = rng.random_range(0..2 * DiskMessage::MAX_ENCODED_LEN);
                buf.resize(n, 0);
                rng.fill_bytes(&mut buf);
            } else {
                // A valid encoding with a few bytes flipped, cut or extended.
                buf.extend_from_slice(&valid);
                for _ in 0..rng.random_range(1..4) {
                    let k = rng.random_range(0..buf.len());
                    buf[k] = rng.random();
                }
                let n = rng.random_range(valid.len() - 3..valid.len() + 3);
                buf.resize(n, rng.random());
            }
            if let Ok(m) = DiskMessage::from_bytes(&buf) {
                m.validate().unwrap();
                decoded += 1;
            }
        }
        // Flipped payload bytes mostly still decode into valid messages.
        assert!(decoded > 1000, "{decoded}");
    }

    #[test]
    fn serde_derives_work_with_other_formats() {
        let m = sample();
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("\"robot\":3"), "{json}");
        assert_eq!(serde_json::from_str::<DiskMessage>(&json).unwrap(), m);
    }
}
