use jounce::analysis::*;
use jounce::model::QuarterCarParams;
fn main() {
    let p = QuarterCarParams::paper();
    for f in [0.5, 1.0, 2.0, 5.0, 10.0, 20.0] {
        let t = std::time::Instant::now();
        let ss = steady_state(&p, f, &SteadyStateOptions::default()).unwrap();
        let y2 = ss.get(Quantity::Y2);
        let y1 = ss.get(Quantity::Y1);
        let ident = -(p.c2_rebound - p.c2_compression) * ss.rebound_travel * f / p.k2;
        println!(
            "{f} Hz: periods {} sw {} mean y1 {:e} mean y2 {:.6} amp {:.6} ratio {:.8} pred {:.8} ident {:e} {:?}",
            ss.periods,
            ss.switches_per_period,
            y1.mean,
            y2.mean,
            y2.amp,
            y2.mean / y2.amp,
            -2.0 * (p.c2_rebound - p.c2_compression) * f / p.k2,
            y2.mean - ident,
            t.elapsed()
        );
    }
    let freqs = frequency_grid(0.5, 20.0, 100).unwrap();
    let t = std::time::Instant::now();
    let pts = sweep(&p, &freqs, &SweepOptions::default(), &|| {}).unwrap();
    println!("sweep {:?}", t.elapsed());
    let f = fig13(&p, &pts);
    println!("{:?} {:?} {}", f.fit_rms, f.fit_amp, f.slope_eq15);
}
