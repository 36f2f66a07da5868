//! [`FieldPath`]: where in a configuration an invalid value sits, as key names and indices
//! (`sensor.cutoff_hz`, `limits.max_velocity[1]`, `links[0].mass`).
//!
//! The core's validation sets the path of the field it rejects, and each enclosing
//! configuration puts its own key in front ([`FieldPath::within`]): the sensor says
//! `cutoff_hz`, the controller that validates it makes that `sensor.cutoff_hz`. Front ends map
//! the path to what their users see (a file, line and key; a form field). A path is plain data
//! of at most [`FieldPath::MAX_DEPTH`] segments, so making, prefixing and comparing one
//! allocates nothing.

use std::fmt;

/// One step of a [`FieldPath`]: a key of a struct or table, or a 0-based index into a vector,
/// matrix row or list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Segment {
    /// A key name (`sensor`, `cutoff_hz`).
    Key(&'static str),
    /// A 0-based index (`[1]`): a vector's component, a matrix's row then column, a list's item.
    Index(usize),
}

/// The path of a configuration field: key names and 0-based indices, outermost first.
///
/// Displayed as dotted keys with bracketed indices: `sensor.cutoff_hz`,
/// `limits.max_velocity[1]`, `mass[0][1]`. Compares equal to a `&str` of that form. Built from
/// such a string ([`FieldPath::parse`], `From<&'static str>`) or segment by segment
/// ([`FieldPath::key`], [`FieldPath::index`]); enclosing configurations add their key in front
/// with [`FieldPath::within`]. Holds at most [`FieldPath::MAX_DEPTH`] segments; a deeper path
/// keeps its outermost ones, which still name an enclosing field.
#[derive(Clone, Copy)]
pub struct FieldPath {
    segments: [Segment; FieldPath::MAX_DEPTH],
    len: u8,
}

impl FieldPath {
    /// Most segments a path holds (`sensor.mount.offset[2]` has four).
    pub const MAX_DEPTH: usize = 5;

    /// The empty path (the configuration as a whole).
    #[must_use]
    pub const fn root() -> Self {
        Self {
            segments: [Segment::Index(0); Self::MAX_DEPTH],
            len: 0,
        }
    }

    /// The path of the single key `name` (not split at dots; see [`FieldPath::parse`]).
    #[must_use]
    pub const fn key(name: &'static str) -> Self {
        let mut p = Self::root();
        p.segments[0] = Segment::Key(name);
        p.len = 1;
        p
    }

    /// Reads a dotted path with bracketed indices (`links[1].mass`, `sensor.cutoff_hz`). A
    /// bracket that does not hold a number is kept as part of its key.
    #[must_use]
    pub fn parse(path: &'static str) -> Self {
        let mut p = Self::root();
        for part in path.split('.').filter(|s| !s.is_empty()) {
            let (name, mut rest) = part
                .split_once('[')
                .map_or((part, ""), |(n, _)| (n, &part[n.len()..]));
            let mut indices = [0usize; Self::MAX_DEPTH];
            let mut count = 0;
            let mut well_formed = true;
            while let Some(inner) = rest.strip_prefix('[') {
                match inner.split_once(']').map(|(i, r)| (i.parse::<usize>(), r)) {
                    Some((Ok(i), r)) if count < indices.len() => {
                        indices[count] = i;
                        count += 1;
                        rest = r;
                    }
                    _ => {
                        well_formed = false;
                        break;
                    }
                }
            }
            if !well_formed || !rest.is_empty() {
                p.push(Segment::Key(part));
                continue;
            }
            if !name.is_empty() {
                p.push(Segment::Key(name));
            }
            for &i in &indices[..count] {
                p.push(Segment::Index(i));
            }
        }
        p
    }

    fn push(&mut self, s: Segment) {
        if let Some(slot) = self.segments.get_mut(usize::from(self.len)) {
            *slot = s;
            self.len += 1;
        }
    }

    /// This path followed by the key `name`.
    #[must_use]
    pub fn join(mut self, name: &'static str) -> Self {
        self.push(Segment::Key(name));
        self
    }

    /// This path followed by the 0-based index `i`.
    #[must_use]
    pub fn index(mut self, i: usize) -> Self {
        self.push(Segment::Index(i));
        self
    }

    /// This path inside `outer` (`cutoff_hz` within `sensor` is `sensor.cutoff_hz`); `outer`
    /// is parsed as [`FieldPath::parse`] reads it.
    #[must_use]
    pub fn within(self, outer: &'static str) -> Self {
        let mut p = Self::parse(outer);
        for &s in self.segments() {
            p.push(s);
        }
        p
    }

    /// The segments, outermost first.
    #[must_use]
    pub fn segments(&self) -> &[Segment] {
        &self.segments[..usize::from(self.len)]
    }

    /// `true` for the empty path.
    #[must_use]
    pub fn is_root(&self) -> bool {
        self.len == 0
    }

    /// The path without its trailing indices (`limits.max_velocity[1]` gives
    /// `limits.max_velocity`): the field that holds the element.
    #[must_use]
    pub fn without_indices(&self) -> Self {
        let mut p = *self;
        while let Some(Segment::Index(_)) = p.segments().last() {
            p.len -= 1;
        }
        p
    }

    /// The trailing indices (`[1]` of `limits.max_velocity[1]`, `[0, 1]` of `mass[0][1]`),
    /// outermost first.
    pub fn trailing_indices(&self) -> impl Iterator<Item = usize> + '_ {
        let keep = self.without_indices().len;
        self.segments()[usize::from(keep)..]
            .iter()
            .filter_map(|s| match s {
                Segment::Index(i) => Some(*i),
                Segment::Key(_) => None,
            })
    }

    /// The last key name (`cutoff_hz` of `sensor.cutoff_hz`, `max_velocity` of
    /// `limits.max_velocity[1]`), `""` for a path without keys.
    #[must_use]
    pub fn leaf(&self) -> &'static str {
        self.segments()
            .iter()
            .rev()
            .find_map(|s| match s {
                Segment::Key(k) => Some(*k),
                Segment::Index(_) => None,
            })
            .unwrap_or("")
    }

    /// `true` when the path begins with the segments of `prefix` (a dotted path as
    /// [`FieldPath::parse`] reads it, compared without allocating).
    #[must_use]
    pub fn starts_with(&self, prefix: &'static str) -> bool {
        let p = Self::parse(prefix);
        self.segments().starts_with(p.segments())
    }
}

// Equality and hashing see the segments in use only, not the unused slots behind them.
impl PartialEq for FieldPath {
    fn eq(&self, other: &Self) -> bool {
        self.segments() == other.segments()
    }
}

impl Eq for FieldPath {}

impl std::hash::Hash for FieldPath {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.segments().hash(state);
    }
}

impl Default for FieldPath {
    fn default() -> Self {
        Self::root()
    }
}

impl From<&'static str> for FieldPath {
    fn from(path: &'static str) -> Self {
        Self::parse(path)
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, s) in self.segments().iter().enumerate() {
            match s {
                Segment::Key(k) if n == 0 => f.write_str(k)?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

impl fmt::Debug for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "FieldPath({self})")
    }
}

/// Compares the displayed form with `rest` piece by piece, allocating nothing.
struct Matcher<'a> {
    rest: &'a str,
    equal: bool,
}

impl fmt::Write for Matcher<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        match self.rest.strip_prefix(s) {
            Some(r) if self.equal => self.rest = r,
            _ => self.equal = false,
        }
        Ok(())
    }
}

impl PartialEq<str> for FieldPath {
    fn eq(&self, other: &str) -> bool {
        let mut m = Matcher {
            rest: other,
            equal: true,
        };
        fmt::write(&mut m, format_args!("{self}")).is_ok() && m.equal && m.rest.is_empty()
    }
}

impl PartialEq<&str> for FieldPath {
    fn eq(&self, other: &&str) -> bool {
        self == *other
    }
}

impl PartialEq<FieldPath> for &str {
    fn eq(&self, other: &FieldPath) -> bool {
        other == *self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_displays_keys_and_indices() {
        for s in [
            "sensor.cutoff_hz",
            "limits.max_velocity[1]",
            "links[0].mass",
            "mass[0][1]",
            "step",
            "",
        ] {
            let p = FieldPath::parse(s);
            assert_eq!(p.to_string(), s);
            assert_eq!(p, s);
        }
        let p = FieldPath::parse("limits.max_velocity[1]");
        assert_eq!(
            p.segments(),
            [
                Segment::Key("limits"),
                Segment::Key("max_velocity"),
                Segment::Index(1)
            ]
        );
        // A bracket without a number stays part of the key.
        assert_eq!(FieldPath::parse("a[x]").segments(), [Segment::Key("a[x]")]);
        assert_ne!(p, "limits.max_velocity[2]");
        assert_ne!(p, "limits.max_velocity");
        assert_ne!(p, "limits.max_velocity[1].x");
    }

    #[test]
    fn enclosing_configs_prefix_their_key() {
        let p = FieldPath::key("cutoff_hz").within("sensor");
        assert_eq!(p, "sensor.cutoff_hz");
        let q = FieldPath::key("offset").index(2).within("mount").within("sensor");
        assert_eq!(q, "sensor.mount.offset[2]");
        assert_eq!(q.leaf(), "offset");
        assert_eq!(q.without_indices(), "sensor.mount.offset");
        // Paths compare by their segments, whatever was cut from them.
        assert_eq!(q.without_indices(), FieldPath::parse("sensor.mount.offset"));
        assert_eq!(q.trailing_indices().collect::<Vec<_>>(), [2]);
        assert!(q.starts_with("sensor.mount"));
        assert!(!q.starts_with("sensor.tool"));
        // Too deep: the outermost segments are kept.
        let deep = FieldPath::parse("a.b.c.d.e.f.g");
        assert_eq!(deep, "a.b.c.d.e");
    }
}
