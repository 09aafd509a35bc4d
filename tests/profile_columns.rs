//! The derived columns of profiles.csv (shear rate, I, mubar) are right at
//! the plate too: with a stress wall at constant pressure the steady
//! momentum balance gives mubar = mu_w everywhere, so every cell, the one at
//! the plate included, has I = I_inv(mu_w).

mod common;
use common::{case, run};

#[test]
fn stress_wall_cells_have_the_wall_inertial_number_at_steady_state() {
    let c = case("fig3-rd2", &["wall.condition=stress", "grid.cells=50"]);
    let (p, o) = run(&c);
    let i_w = p.scene.params.rheology.inverse(p.scene.params.mu_w);
    let cells = p.disc.cells(&o.last().y);
    for (k, cell) in cells.iter().enumerate() {
        // Cell values average two faces; the faces' I differ only through
        // the discrete phi gradient (dbar varies), well under 1%.
        assert!((cell.inertial_number / i_w - 1.0).abs() < 1e-2, "cell {k}: I = {} vs {i_w}", cell.inertial_number);
        assert!((cell.mu_bar / p.scene.params.mu_w - 1.0).abs() < 1e-2, "cell {k}: mubar = {}", cell.mu_bar);
    }
}
