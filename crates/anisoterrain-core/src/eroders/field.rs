//! Coefficients that are either one value for every node or one value per node: an
//! erodibility, a diffusivity, an uplift rate.
//!
//! A [`Field`] only borrows its values; an eroder checks it against its own domain and node
//! count when it is built or used (the domain depends on the coefficient: an erodibility must
//! be >= 0, an uplift rate may be negative).

use rayon::prelude::*;

use crate::error::{CoreError, Result};

/// Nodes per parallel task of a field's check.
const CHECK_CHUNK: usize = 1 << 16;

/// One value for every node, or one value per node (flat row-major node index).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field<'a> {
    values: Values<'a>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Values<'a> {
    Uniform(f64),
    PerNode(&'a [f64]),
}

/// The values a coefficient may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Domain {
    /// Finite and >= 0.
    NonNegative,
    /// Finite, any sign.
    Finite,
}

impl Domain {
    fn holds(self, v: f64) -> bool {
        match self {
            Domain::NonNegative => v.is_finite() && v >= 0.0,
            Domain::Finite => v.is_finite(),
        }
    }

    fn expected(self) -> &'static str {
        match self {
            Domain::NonNegative => "finite and >= 0",
            Domain::Finite => "finite",
        }
    }
}

impl<'a> Field<'a> {
    /// The same value at every node.
    pub fn uniform(value: f64) -> Self {
        Field {
            values: Values::Uniform(value),
        }
    }

    /// One value per node, `values[i]` at node `i`.
    pub fn per_node(values: &'a [f64]) -> Self {
        Field {
            values: Values::PerNode(values),
        }
    }

    /// The value at node `i` (which the eroder has checked is a node of the field).
    #[inline(always)]
    pub(crate) fn at(&self, i: usize) -> f64 {
        match self.values {
            Values::Uniform(v) => v,
            Values::PerNode(values) => values[i],
        }
    }

    /// The value when it is the same at every node.
    pub(crate) fn as_uniform(&self) -> Option<f64> {
        match self.values {
            Values::Uniform(v) => Some(v),
            Values::PerNode(_) => None,
        }
    }

    /// Check that a per-node field has one value per node (`nodes`); `name` names it in
    /// the error.
    pub(crate) fn check_len(&self, name: &'static str, nodes: usize) -> Result<()> {
        match self.values {
            Values::PerNode(values) if values.len() != nodes => Err(CoreError::Shape(format!(
                "{name} must have one value per node ({nodes}), got {}",
                values.len()
            ))),
            _ => Ok(()),
        }
    }

    /// Check every value against `domain` (`name` names the field in the error). The first
    /// offending node is the one reported, whatever the number of threads.
    pub(crate) fn check_values(&self, name: &'static str, domain: Domain) -> Result<()> {
        match self.values {
            Values::Uniform(v) => {
                if domain.holds(v) {
                    Ok(())
                } else {
                    Err(CoreError::invalid(name, domain.expected(), v))
                }
            }
            Values::PerNode(values) => {
                let bad =
                    values
                        .par_chunks(CHECK_CHUNK)
                        .enumerate()
                        .find_map_first(|(c, chunk)| {
                            chunk
                                .iter()
                                .position(|&v| !domain.holds(v))
                                .map(|k| c * CHECK_CHUNK + k)
                        });
                match bad {
                    None => Ok(()),
                    Some(i) => Err(CoreError::invalid(
                        name,
                        domain.expected(),
                        format!("{} at node {i}", values[i]),
                    )),
                }
            }
        }
    }

    /// [`check_len`](Self::check_len) then [`check_values`](Self::check_values).
    pub(crate) fn check(&self, name: &'static str, nodes: usize, domain: Domain) -> Result<()> {
        self.check_len(name, nodes)?;
        self.check_values(name, domain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_and_per_node_values() {
        let values = [1.0, 2.0, 3.0];
        assert_eq!(Field::uniform(4.0).at(2), 4.0);
        assert_eq!(Field::per_node(&values).at(1), 2.0);
        assert_eq!(Field::uniform(4.0).as_uniform(), Some(4.0));
        assert_eq!(Field::per_node(&values).as_uniform(), None);
    }

    #[test]
    fn check_names_the_first_bad_node() {
        let mut values = vec![1.0; 300_000];
        values[200_001] = -1.0;
        values[250_000] = f64::NAN;
        let err = Field::per_node(&values)
            .check("k", values.len(), Domain::NonNegative)
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "k must be finite and >= 0, got -1 at node 200001"
        );
        assert!(Field::per_node(&values)
            .check("u", values.len(), Domain::Finite)
            .is_err());
        values[250_000] = 0.0;
        assert!(Field::per_node(&values)
            .check("u", values.len(), Domain::Finite)
            .is_ok());
        let err = Field::per_node(&values)
            .check("k", 3, Domain::Finite)
            .unwrap_err();
        assert!(err
            .to_string()
            .starts_with("k must have one value per node (3)"));
        assert!(Field::uniform(f64::INFINITY)
            .check("k", 1, Domain::Finite)
            .is_err());
        assert!(Field::uniform(-0.5).check("u", 1, Domain::Finite).is_ok());
    }
}
