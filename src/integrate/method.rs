//! The integrators, described by one table: adding a method is a row here plus, if it needs a
//! new scheme, an arm in [`super::stepper`].

use serde::{Deserialize, Serialize};

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Classical RK4 with fixed step `h`, stepping blindly across the discontinuities.
    Rk4,
    /// Dormand-Prince 5(4), adaptive, stepping blindly.
    Dopri5,
    /// Dormand-Prince 8(5,3), adaptive, stepping blindly.
    Dop853,
    /// Dopri5, stopping and restarting at every boundary of the field.
    Dopri5Regions,
    /// Dop853, stopping and restarting at every boundary of the field.
    Dop853Regions,
}

impl Default for Method {
    /// `dop853-regions`.
    fn default() -> Self {
        Method::Dop853Regions
    }
}

/// The `ode_solvers` scheme a method steps with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    Rk4,
    Dopri5,
    Dop853,
}

/// What a method is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Info {
    pub name: &'static str,
    pub scheme: Scheme,
    /// Order of the propagated solution.
    pub order: u8,
    /// Order of the embedded error estimate; `None` for a fixed-step method.
    pub embedded: Option<u8>,
    /// Stops at every boundary of the field and restarts with the next region's formula.
    pub regions: bool,
}

impl Info {
    pub fn adaptive(&self) -> bool {
        self.embedded.is_some()
    }
}

impl Method {
    /// Every method, in the order the study and its charts list them.
    pub const ALL: [Method; 5] = [
        Method::Rk4,
        Method::Dopri5,
        Method::Dop853,
        Method::Dopri5Regions,
        Method::Dop853Regions,
    ];

    /// The method table.
    pub const fn info(self) -> Info {
        let (name, scheme, order, embedded, regions) = match self {
            Method::Rk4 => ("rk4", Scheme::Rk4, 4, None, false),
            Method::Dopri5 => ("dopri5", Scheme::Dopri5, 5, Some(4), false),
            Method::Dop853 => ("dop853", Scheme::Dop853, 8, Some(5), false),
            Method::Dopri5Regions => ("dopri5-regions", Scheme::Dopri5, 5, Some(4), true),
            Method::Dop853Regions => ("dop853-regions", Scheme::Dop853, 8, Some(5), true),
        };
        Info {
            name,
            scheme,
            order,
            embedded,
            regions,
        }
    }

    pub fn name(self) -> &'static str {
        self.info().name
    }

    pub fn uses_regions(self) -> bool {
        self.info().regions
    }

    pub fn is_fixed_step(self) -> bool {
        !self.info().adaptive()
    }

    /// Where in [`Method::ALL`] this method stands.
    pub fn index(self) -> usize {
        Method::ALL
            .iter()
            .position(|m| *m == self)
            .expect("every method is listed")
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "{s:?} is not a method: use one of {}",
                    Method::ALL.map(|m| m.name()).join(", ")
                )
            })
    }
}
