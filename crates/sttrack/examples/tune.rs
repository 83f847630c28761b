use sttrack::closed_loop::{InitialOffset, SimSettings, run};
use sttrack::control::ControllerConfig;
use sttrack::judgement::{JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::planning::{PlanSettings, Sampling, SpeedNoise, plan};
use sttrack::road::ReferencePath;
use sttrack::road::{Alignment, ElementSpec};
use sttrack::vehicle::VehicleParams;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let road = Alignment::from_elements(
        0.0,
        0.0,
        0.3,
        0.0,
        &[
            ElementSpec::Line { length: 300.0 },
            ElementSpec::Clothoid {
                length: 100.0,
                curvature_start: 0.0,
                curvature_end: 1.0 / 1000.0,
            },
            ElementSpec::Arc {
                length: 400.0,
                curvature: 1.0 / 1000.0,
            },
            ElementSpec::Clothoid {
                length: 100.0,
                curvature_start: 1.0 / 1000.0,
                curvature_end: 0.0,
            },
            ElementSpec::Line { length: 200.0 },
            ElementSpec::Clothoid {
                length: 80.0,
                curvature_start: 0.0,
                curvature_end: -1.0 / 800.0,
            },
            ElementSpec::Arc {
                length: 200.0,
                curvature: -1.0 / 800.0,
            },
            ElementSpec::Clothoid {
                length: 80.0,
                curvature_start: -1.0 / 800.0,
                curvature_end: 0.0,
            },
            ElementSpec::Line { length: 134.0 },
        ],
    )
    .unwrap();
    let v0: f64 = std::env::var("V0")
        .map(|v| v.parse().unwrap())
        .unwrap_or(0.0);
    let ps = PlanSettings {
        noise: Some(SpeedNoise::default()),
        initial_speed: v0,
        ..Default::default()
    };
    let target = plan(&road, &ps, Sampling::Time { dt: 0.01 }).unwrap();
    if std::env::var("PROF").is_ok() {
        let t = std::time::Instant::now();
        let mut h = Some(0.0);
        let mut acc = 0.0;
        for k in 0..9000 {
            let s = k as f64 * 0.17;
            let p = road.pose_at(s);
            let q = road.project(p.x + 0.01, p.y - 0.02, h).unwrap();
            h = Some(q.pose.s);
            acc += q.offset;
        }
        let t2 = std::time::Instant::now();
        let mut a2 = 0.0;
        for k in 0..9000 {
            let s = k as f64 * 0.17;
            a2 += road.pose_at(s).x;
        }
        println!("9000 pose_at {:?} {a2}", t2.elapsed());
        println!("9000 projections {:?} {acc}", t.elapsed());
        let t = std::time::Instant::now();
        for _ in 0..10 {
            let _ = sttrack::control::lqr::GainTable::build(
                &VehicleParams::default(),
                0.01,
                &Default::default(),
            )
            .unwrap();
        }
        println!("table build {:?}", t.elapsed() / 10);
        let t = std::time::Instant::now();
        let mut c = target.cursor();
        let mut acc = 0.0;
        for k in 0..9000 {
            acc += c
                .state_at(k as f64 * 0.01, sttrack::trajectory::OutOfSpan::Clamp)
                .unwrap()
                .x;
        }
        println!("9000 cursor {:?} {acc}", t.elapsed());
        return;
    }
    let names: Vec<&str> = if args.len() > 1 {
        args[1].split(',').collect()
    } else {
        vec![
            "paper",
            "dual-pid",
            "speed-pid",
            "speed-pid+comp",
            "stanley",
            "pure-pursuit",
        ]
    };
    let dts: Vec<f64> = if args.len() > 2 {
        args[2].split(',').map(|s| s.parse().unwrap()).collect()
    } else {
        vec![0.01, 0.1]
    };
    let dv: f64 = if args.len() > 3 {
        args[3].parse().unwrap()
    } else {
        0.0
    };
    for name in &names {
        for &dt in &dts {
            let mut cfg = ControllerConfig::named(name).unwrap();
            if let Ok(t) = std::env::var("TOMEGA") {
                cfg.compensation.t_omega_s = t.parse().unwrap();
            }
            if let sttrack::control::LateralSettings::Stanley(ref mut l) = cfg.lateral {
                if let Ok(q) = std::env::var("SK") {
                    l.k = q.parse().unwrap();
                }
                if let Ok(q) = std::env::var("SH") {
                    l.k_heading = q.parse().unwrap();
                }
            }
            if let sttrack::control::LateralSettings::Lqr(ref mut l) = cfg.lateral {
                if let Ok(q) = std::env::var("Q0") {
                    l.q[0] = q.parse().unwrap();
                }
                if let Ok(q) = std::env::var("Q2") {
                    l.q[2] = q.parse().unwrap();
                }
                if let Ok(q) = std::env::var("R") {
                    l.r = q.parse().unwrap();
                }
                if let Ok(q) = std::env::var("AUG") {
                    l.actuator_state = q == "1";
                }
                if let Ok(q) = std::env::var("DC") {
                    l.delay_compensation = q == "1";
                }
                if let Ok(q) = std::env::var("LA") {
                    l.lookahead_time_s = q.parse().unwrap();
                }
            }
            let veh =
                VehicleParams::preset(&std::env::var("VEH").unwrap_or("default".into())).unwrap();
            let sim = SimSettings {
                dt_s: dt,
                initial: InitialOffset {
                    speed_mps: dv,
                    ..Default::default()
                },
                ..Default::default()
            };
            let t = std::time::Instant::now();
            let r = run(&target, &road, &veh, &cfg, &sim).unwrap();
            let el = t.elapsed();
            let act = r.trajectory(&target).unwrap();
            let ev = evaluate(&target, &act, &JudgementSettings::default());
            let s = Summary::from_deviations(&ev.deviations);
            let ll = s.lead_lag.unwrap();
            let lat = s.lateral.unwrap();
            let maxa = r
                .log
                .iter()
                .map(|l| l.accel_cmd_mps2)
                .fold(f64::MIN, f64::max);
            let mina = r
                .log
                .iter()
                .map(|l| l.accel_cmd_mps2)
                .fold(f64::MAX, f64::min);
            let last_ll = ev
                .deviations
                .iter()
                .rev()
                .nth(500)
                .map(|d| d.lead_lag)
                .unwrap_or(0.0);
            let rec = ev
                .deviations
                .iter()
                .filter(|d| d.lead_lag.abs() > 0.5)
                .map(|d| d.t)
                .fold(0.0, f64::max);
            let jerk = r
                .log
                .windows(2)
                .map(|w| ((w[1].accel_cmd_mps2 - w[0].accel_cmd_mps2) / dt).abs())
                .fold(0.0, f64::max);
            println!(
                "recovered after {rec:.2} s, max cmd jerk {jerk:.2}, t_omega {}",
                cfg.compensation.t_omega_s
            );
            println!(
                "{name:15} dt={dt:5} {} ll max {:.3} rms {:.3} | lat max {:.4} rms {:.4} | spd rms {:.3} | a [{mina:.2},{maxa:.2}] ll@end-5s {:.3} | {:?}",
                r.status,
                ll.max_abs,
                ll.rms,
                lat.max_abs,
                lat.rms,
                s.speed_error.unwrap().rms,
                last_ll,
                el
            );
        }
    }
}
#[allow(dead_code)]
fn _unused() {}
#[allow(dead_code)]
pub fn prof() {}
