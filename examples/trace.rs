// temporary: trace the start from rest
use granstokes::case::{parse_set, Case};
use granstokes::solve::{build_integrator, Problem};
use std::rc::Rc;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sets: Vec<_> = args.iter().map(|s| parse_set(s).unwrap()).collect();
    let case = Case::load("fig3-rd2", &sets).unwrap();
    let p = Problem::new(&case).unwrap();
    let d = Rc::new(p.disc.clone());
    let mut cv = build_integrator(d.clone(), &p.y0, &case).unwrap();
    let mut lastcf = 0;
    for k in 0..3000 {
        let t = cv.step(1.0).unwrap();
        let s = cv.stats();
        let le = cv.weighted_local_errors().unwrap();
        let (imax, _) = le.iter().enumerate().fold((0, 0.0), |a, (i, &v)| if v.abs() > a.1 { (i, v.abs()) } else { a });
        let y = cv.y();
        if k % 50 == 0 || s.nonlin_conv_fails - lastcf > 0 && k % 5 == 0 {
            let cells = d.cells(y);
            let i = if d.len() == 2 * d.n { imax / 2 } else { imax };
            println!("step {} t {:.4e} h {:.3e} q {} cf {} maxerr comp {} (cell {}) u {:.3e} I(cell) {:.3e} I(cell-1) {:.3e}", s.steps, t, s.last_step, s.last_order, s.nonlin_conv_fails - lastcf, imax, i, cells[i].u_hat, cells[i].inertial_number, cells[i.saturating_sub(1)].inertial_number);
        }
        lastcf = s.nonlin_conv_fails;
        if t >= 1.0 { break; }
    }
}
