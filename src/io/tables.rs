//! The DIRK tables' stiff limits as a Markdown table (`granstokes cases
//! --tables`, the table of docs/numerics.md, "The embedding's stiff
//! limit"): for each implicit table the program can run, its stages and
//! orders, its `γ`, `|R(z)|` and the embedded error estimate per unit
//! `y_n`, raw `|R − R̂|` and filtered `|R − R̂| / |1 − γz|`, at
//! `z = −1e2, −1e4, −1e6` (sundials_wrap::Tableau).

use sundials_wrap::{Tableau, DIRK_TABLES};

/// Where the stability functions are evaluated.
pub const STIFF_Z: [f64; 3] = [-1e2, -1e4, -1e6];

/// A number in three significant digits.
fn g3(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if (1e-3..1e4).contains(&v.abs()) {
        let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.2e}")
    }
}

/// The table, one row per name of `DIRK_TABLES`.
pub fn stiff_limits_markdown() -> String {
    let z = STIFF_Z;
    let mut s = String::from(
        "| table | stages | q | p | γ | \\|R(−1e6)\\| | raw −1e2 | raw −1e4 | raw −1e6 | filtered −1e2 | filtered −1e4 | filtered −1e6 |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for name in DIRK_TABLES {
        let row = match Tableau::dirk(name) {
            Ok(t) => {
                let e: Vec<(f64, f64)> = z.iter().map(|&z| t.estimate(z)).collect();
                format!(
                    "| `{name}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                    t.s,
                    t.q,
                    t.p,
                    g3(t.gamma()),
                    g3(t.stability(z[2]).0.abs()),
                    g3(e[0].0),
                    g3(e[1].0),
                    g3(e[2].0),
                    g3(e[0].1),
                    g3(e[1].1),
                    g3(e[2].1)
                )
            }
            Err(err) => format!("| `{name}` | {err} |\n"),
        };
        s.push_str(&row);
    }
    s
}
