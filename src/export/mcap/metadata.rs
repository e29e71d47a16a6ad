//! The file's metadata record (`stripes.wave`): the flow, the wave's points, the run's settings
//! and how to read the recording's time and space.

use crate::paths::PathsData;
use std::collections::BTreeMap;

/// Key facts of the run, for the file's metadata record.
pub fn metadata(data: &PathsData, mix: &str) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    put("lambda", data.lambda.to_string());
    put("width", data.width.to_string());
    put("mix", mix.to_string());
    put("small_fraction", data.small_fraction.to_string());
    if let Some(w) = &data.wave {
        put("xi_a", w.xi_a.to_string());
        put("xi_b", w.xi_b.to_string());
        put("xi_c", w.xi_c.to_string());
        put("xi_d", w.xi_d.to_string());
        put("psi_a", w.psi_a.to_string());
        put("psi_c", w.psi_c.to_string());
        put("phi_eye", w.phi_eye.to_string());
    }
    put("dt", data.dt.to_string());
    put("t_end", data.t_end.to_string());
    put("method", data.settings.method.name().to_string());
    put("rtol", data.settings.rtol.to_string());
    put(
        "time_scale",
        "log_time_ns = t * 1e9 from the Unix epoch, with t in rotation units 1/Omega (t = 0 at 1970-01-01T00:00:00Z; one unit plays as one second)"
            .into(),
    );
    put(
        "x_units",
        "x in units u*/Omega, Lambda times the u* H/q of (7.3b)".into(),
    );
    put("frame", "x downslope, y cross-slope, z normal to the slope; species side by side in y (see each entity's y_offset)".into());
    m
}
