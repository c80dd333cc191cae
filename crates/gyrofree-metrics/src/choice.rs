//! Named choices (a method, a padding, a BrIC set, a DAMAGE convention): one list of names and
//! one parser per choice, shared by the command line (its possible values and their help) and
//! the Python package (its keyword arguments), so that a name is spelled and refused alike
//! everywhere.

/// A choice known by name.
pub trait Choice: Copy + Default + 'static {
    /// What is being chosen, for messages (`"method"`, `"padding"`).
    const KIND: &'static str;
    /// Every choice that has a name, in the order the help lists them.
    const ALL: &'static [Self];

    /// The name the command line, the files and Python spell.
    fn name(self) -> &'static str;

    /// One line of help.
    fn help(self) -> &'static str;

    /// Every name, in order.
    #[must_use]
    fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|c| c.name()).collect()
    }

    /// The choice of this name.
    ///
    /// # Errors
    /// [`UnknownChoice`] naming the choices for any other name.
    fn from_name(name: &str) -> Result<Self, UnknownChoice> {
        Self::ALL
            .iter()
            .copied()
            .find(|c| c.name() == name)
            .ok_or_else(|| UnknownChoice {
                kind: Self::KIND,
                name: name.to_owned(),
                expected: Self::names(),
            })
    }
}

/// A name that is none of a choice's names.
///
/// # Examples
/// ```
/// use gyrofree_metrics::DamageConvention;
/// use gyrofree_metrics::choice::Choice;
/// let e = DamageConvention::from_name("upside-down").unwrap_err();
/// assert_eq!(e.to_string(), r#"unknown convention "upside-down" (expected "reference" or "as-is")"#);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} {name:?} (expected {})", alternatives(expected))]
pub struct UnknownChoice {
    /// What was being chosen.
    pub kind: &'static str,
    /// The name given.
    pub name: String,
    /// The names there are.
    pub expected: Vec<&'static str>,
}

fn alternatives(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    match quoted.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}
