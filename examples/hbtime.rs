use std::time::Instant;
use nalgebra::DMatrix;
use vibration_service::solver::linalg::{C64, hessenberg::{Hessenberg, solve_shifted}};
fn main() {
    let n = 400;
    let mut s: u64 = 1;
    let a = DMatrix::from_fn(n, n, |_, _| { s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5 });
    let t = Instant::now();
    let hs = Hessenberg::new(&a);
    println!("hessenberg {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let c: Vec<C64> = (0..n).map(|i| C64::new(i as f64, 1.0)).collect();
    let shifts: Vec<C64> = (0..1000).map(|k| C64::new(0.0, 0.003 * k as f64)).collect();
    for _ in 0..3 {
        let t = Instant::now();
        let z = solve_shifted(&hs.h, &shifts, &c);
        println!("1000 solves {:.1} ms ({})", t.elapsed().as_secs_f64() * 1e3, z.iter().filter(|x| x.is_some()).count());
    }
}
