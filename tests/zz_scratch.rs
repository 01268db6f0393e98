use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::model::forward::forward_kinematics;
use stewart_opt::{Platform, Pose, KinematicModel, FkOptions};
use nalgebra::{DVector, Matrix6, Vector6};
use std::time::Instant;
#[test]
fn scratch() {
    let p = Platform::from_file(std::path::Path::new("problems/fau.toml")).unwrap();
    let d = DVector::from_fn(132, |i, _| 1e-3 * ((i as f64) * 1.3).sin());
    let m = AccurateModel::new(&p).with_deviations(&d).unwrap();
    let poses: Vec<Pose> = (0..200).map(|k| { let t = k as f64 * 0.1; Pose::from_rpy_deg(t.sin(), (1.3*t).cos()*0.8, 5.5 + 0.8*(0.7*t).sin(), 8.0*t.cos(), 5.0*(2.0*t).sin(), 4.0*t.sin()) }).collect();
    let rs: Vec<Vector6<f64>> = poses.iter().map(|x| m.readings(x).unwrap()).collect();
    let mut it = 0; let mut li = 0;
    for r in &rs { it += forward_kinematics(&m, r, None, &FkOptions::default()).unwrap().iterations; }
    for x in &poses { for i in 0..6 { li += m.leg(i).inverse(x, &m.ik).unwrap().iterations; } }
    println!("fk iters avg {} leg iters avg {}", it as f64 / 200.0, li as f64 / 1200.0);
    let n = 200000;
    let t = Instant::now(); let mut s = 0.0;
    for k in 0..n { s += m.leg(k % 6).closed_form(&poses[k % 200]).unwrap()[2]; }
    println!("closed form {:.1} ns", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    for k in 0..n { s += m.leg(k % 6).forward_and_jacobian(&Vector6::new(1.0+ (k%7) as f64*0.01, 1.5, 6.0, 0.3, 1.2, 1.0)).1[(0,0)]; }
    println!("walk+J {:.1} ns", t.elapsed().as_nanos() as f64 / n as f64);
    let j = m.leg(0).forward_and_jacobian(&Vector6::new(1.0, 1.5, 6.0, 0.3, 1.2, 1.0)).1;
    let t = Instant::now();
    for k in 0..n { let jj = j + Matrix6::identity() * (k as f64 * 1e-9); s += jj.lu().solve(&Vector6::repeat(1.0)).unwrap()[0]; }
    println!("lu {:.1} ns", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    for k in 0..n { let jj = j + Matrix6::identity() * (k as f64 * 1e-9); s += stewart_opt::model::accurate::lu6::Lu6::new(&jj).unwrap().solve(&Vector6::repeat(1.0))[0]; }
    println!("lu6 {:.1} ns", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    for k in 0..n { s += m.leg(k % 6).inverse(&poses[k % 200], &m.ik).unwrap().joints[2]; }
    println!("inverse {:.1} ns {s}", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    for k in 0..n { s += m.leg(k % 6).reading(&poses[k % 200], &m.ik).unwrap(); }
    println!("reading {:.1} ns {s}", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    for k in 0..n { s += m.leg(k % 6).reading_and_gradient(&poses[k % 200], &m.ik).unwrap().1[0]; }
    println!("reading+grad {:.1} ns {s}", t.elapsed().as_nanos() as f64 / n as f64);
    let t = Instant::now();
    for k in 0..n/10 { s += forward_kinematics(&m, &rs[k % 200], None, &FkOptions::default()).unwrap().pose.position.z; }
    println!("fk {:.1} ns {s}", t.elapsed().as_nanos() as f64 / (n/10) as f64);
}
