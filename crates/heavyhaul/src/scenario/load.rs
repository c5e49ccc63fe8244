//! Reading and checking a scenario file.

use super::reader::{line_of, Reader, Section};
use super::*;
use crate::adhesion::Characteristic;
use crate::error::{InputError, InputErrors, Location};
use crate::track::load::load_track_csv;
use crate::train::{Consist, Davis};
use crate::units::{kmh_to_mps, tonnes_to_kg};
use std::path::Path;

/// Reads, parses and checks a scenario file (and the track file it names).
pub fn load(path: &Path) -> Result<Scenario, InputErrors> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(
            path,
            Location::File,
            "",
            format!("cannot read the scenario file: {e}"),
        )
    })?;
    parse(&text, path)
}

/// Parses scenario text; `path` names it in messages and anchors relative file names.
pub fn parse(text: &str, path: &Path) -> Result<Scenario, InputErrors> {
    let table: toml::Table = toml::from_str(text).map_err(|e| {
        let loc = e
            .span()
            .map_or(Location::File, |s| Location::Line(line_of(text, s.start)));
        InputError::new(
            path,
            loc,
            "",
            format!("malformed TOML: {}", e.message().trim()),
        )
    })?;
    let reader = Reader::new(path);
    let scenario = read(&reader, &table, path);
    let errors = reader.errors.into_inner();
    match scenario {
        Some(s) if errors.is_empty() => Ok(s),
        _ => Err(InputErrors(errors)),
    }
}

fn read(r: &Reader, table: &toml::Table, path: &Path) -> Option<Scenario> {
    let root = r.root(table);

    let sc = root.section("scenario");
    let name = sc.string_or("name", "unnamed");
    let description = sc.string_or("description", "");
    let seed = sc.u64_in("seed", 1, 0, u64::MAX >> 1);
    let duration_s = sc.f64_required("duration_s", 1.0, 1.0e6, "s");
    let condition = sc.choice(
        "condition",
        RailCondition::Dry,
        &[
            ("dry", RailCondition::Dry),
            ("wet", RailCondition::Wet),
            ("snow", RailCondition::Snow),
        ],
    );
    let track_name = sc.string_required(
        "track_file",
        "the path of a track CSV, relative to this file",
    );
    sc.finish();

    // Consist.
    let cs = root.section("consist");
    let loco_mass_t = cs.f64_in("locomotive_mass_t", 184.0, 1.0, 1000.0, "t");
    let loco_length_m = cs.f64_in("locomotive_length_m", 32.8, 1.0, 100.0, "m");
    let adhesive_mass_t = cs.f64_in("adhesive_mass_t", loco_mass_t, 1.0, 1000.0, "t");
    let wagons = cs.u64_in("wagon_count", 54, 0, 500) as usize;
    let wagon_mass_t = cs.f64_in("wagon_mass_t", 100.0, 1.0, 200.0, "t");
    let wagon_length_m = cs.f64_in("wagon_length_m", 12.1, 1.0, 50.0, "m");
    cs.finish();
    if adhesive_mass_t > loco_mass_t {
        cs.error(
            "adhesive_mass_t",
            adhesive_mass_t,
            format!("cannot exceed the locomotive mass ({loco_mass_t} t)"),
        );
    }
    let consist = Consist::uniform(
        loco_mass_t,
        loco_length_m,
        adhesive_mass_t,
        wagons,
        wagon_mass_t,
        wagon_length_m,
    );

    let rs = root.section("resistance");
    let davis = Davis {
        c0: rs.f64_in("c0_n_per_kn", 0.9163, 0.0, 20.0, "N/kN"),
        c1: rs.f64_in("c1_n_per_kn_per_mps", 0.01721, 0.0, 1.0, "N/kN per m/s"),
        c2: rs.f64_in(
            "c2_n_per_kn_per_mps2",
            0.001614,
            0.0,
            0.1,
            "N/kN per (m/s)²",
        ),
    };
    rs.finish();
    let train = Train::new(consist, davis);

    let traction = characteristic(
        &root.section("traction"),
        Characteristic::ss4b_traction(),
        &[0.0, 51.5],
        &[627.8, 447.0],
        6400.0,
    );
    let braking = characteristic(
        &root.section("braking"),
        Characteristic::ss4b_braking(),
        &[0.0, 10.0],
        &[0.0, 400.0],
        5570.0,
    );
    let locomotive = Locomotive {
        traction,
        braking,
        adhesive_mass_kg: tonnes_to_kg(adhesive_mass_t),
    };

    // Adhesion.
    let ad = root.section("adhesion");
    let actual_min_factor = ad.f64_in("actual_min_factor", 0.8, 0.05, 1.0, "(fraction of μ0)");
    let range_kind = ad.choice("eta_speed_range", 0u8, &[("full", 0), ("band", 1)]);
    let band = ad.f64_array(
        "operating_band_kmh",
        &[60.0, 80.0],
        (2, 2),
        0.0,
        400.0,
        "km/h",
    );
    let mut curves = RailCondition::ALL.map(|c| c.default_curve());
    for (k, cond) in RailCondition::ALL.into_iter().enumerate() {
        let key: &'static str = cond.name();
        let s = ad.section(key);
        let d = curves[k];
        curves[k] = AdhesionCurve {
            a: s.f64_in("a", d.a, -1e3, 1e3, ""),
            b: s.f64_in("b", d.b, -1e3, 1e3, ""),
            c: s.f64_in("c", d.c, -1e3, 1e3, ""),
            d: s.f64_in("d", d.d, -1e3, 1e3, ""),
        };
        s.finish();
        if let Err(msg) = curves[k].check() {
            s.error(
                "a",
                format!("{:?}", curves[k]),
                format!("adhesion curve for {cond} has no positive peak: {msg}"),
            );
        }
    }
    ad.finish();
    if band[0] >= band[1] {
        ad.error(
            "operating_band_kmh",
            format!("{band:?}"),
            "must be [low, high] with low < high",
        );
    }

    // Platoon geometry.
    let pl = root.section("platoon");
    let trains = pl.u64_in("trains", 4, 1, 1024) as usize;
    let initial_speed_mps = kmh_to_mps(pl.f64_in("initial_speed_kmh", 68.0, 1.0, 300.0, "km/h"));
    let initial_speed_error_mps = pl.f64_in("initial_speed_error_mps", -0.5, -10.0, 10.0, "m/s");
    let initial_spacing_error_m = pl.f64_in("initial_spacing_error_m", 5.0, -500.0, 500.0, "m");
    let standstill_spacing_m = pl.f64_in("standstill_spacing_m", 800.0, 0.0, 1.0e5, "m");
    let safety_margin_m = pl.f64_in("safety_margin_m", 110.0, 0.0, 1.0e4, "m");
    let time_headway_s = pl.f64_in("time_headway_s", 1.0, 0.0, 600.0, "s");
    let train_length_m = pl.f64_in("train_length_m", train.length_m(), 1.0, 1.0e4, "m");
    let leader_start = pl.f64_opt("leader_start_m", -1.0e9, 1.0e9, "m");
    pl.finish();
    if safety_margin_m > standstill_spacing_m {
        pl.error(
            "safety_margin_m",
            safety_margin_m,
            format!("must not exceed standstill_spacing_m ({standstill_spacing_m} m): the desired gap would violate the safety spacing"),
        );
    }

    let ld = root.section("leader");
    let leader = LeaderSettings {
        cruise_speed_mps: kmh_to_mps(ld.f64_in("cruise_speed_kmh", 68.0, 1.0, 300.0, "km/h")),
        speed_gain_per_s: ld.f64_in("speed_gain_per_s", 0.05, 0.0, 2.0, "1/s"),
        speed_limit_margin_mps: kmh_to_mps(ld.f64_in(
            "speed_limit_margin_kmh",
            2.0,
            0.0,
            50.0,
            "km/h",
        )),
        string_feasibility: ld.bool_or("string_feasibility", true),
        follower_reserve_mps2: ld.f64_in("follower_reserve_mps2", 0.004, 0.0, 1.0, "m/s²"),
    };
    ld.finish();

    // Control.
    let ct = root.section("control");
    let sampling_time_s = ct.f64_in("sampling_time_s", 0.5, 0.01, 10.0, "s");
    let horizon_s = ct.f64_in("horizon_s", 20.0, 0.0, 600.0, "s");
    let horizon_steps = (horizon_s / sampling_time_s).round() as usize;
    if horizon_steps == 0 || horizon_steps > 400 {
        ct.error(
            "horizon_s",
            horizon_s,
            format!("must give 1 to 400 steps of sampling_time_s ({sampling_time_s} s); it gives {horizon_steps}"),
        );
    }
    let q = ct.f64_array("q", &[0.5, 0.5], (2, 2), 0.0, 1e6, "(diagonal of Q)");
    let f = ct.f64_array("f", &[0.5, 0.5], (2, 2), 0.0, 1e6, "(diagonal of F)");
    let p = ct.f64_array(
        "p",
        &[4.0, 4.0],
        (2, 2),
        0.0,
        1e6,
        "(diagonal of the paper's P)",
    );
    let control = ControlSettings {
        sampling_time_s,
        horizon_steps,
        q_diag: [q[0], q[1]],
        f_diag: [f[0], f[1]],
        p_diag: [p[0], p[1]],
        r: ct.f64_in("r", 50.0, 0.0, 1e6, ""),
        terminal_weight: ct.choice(
            "terminal_weight",
            TerminalWeight::Riccati,
            &[
                ("riccati", TerminalWeight::Riccati),
                ("paper", TerminalWeight::Paper),
            ],
        ),
        k_tube: ct.f64_in("k_tube", 1.0, -1e3, 1e3, "1/s"),
        input_bound_mps2: ct.f64_in("input_bound_mps2", 0.1, 1e-4, 10.0, "m/s²"),
        slack_weight: ct.f64_in("slack_weight", 1.0e4, 1.0, 1.0e9, ""),
        solver: ct.choice(
            "solver",
            Backend::Fast,
            &[("fast", Backend::Fast), ("clarabel", Backend::Clarabel)],
        ),
        discretisation: ct.choice(
            "discretisation",
            Discretisation::Zoh,
            &[
                ("euler", Discretisation::Euler),
                ("zoh", Discretisation::Zoh),
            ],
        ),
        linearisation_speed_mps: kmh_to_mps(ct.f64_in(
            "linearisation_speed_kmh",
            68.0,
            0.0,
            400.0,
            "km/h",
        )),
    };
    ct.finish();
    if q.iter().chain(&p).all(|&x| x == 0.0) {
        ct.error(
            "q",
            format!("{q:?}"),
            "Q and P cannot both be zero: nothing would be regulated",
        );
    }

    let pd = root.section("pid");
    let pid = PidGains {
        kp: pd.f64_in("kp", 0.02, 0.0, 100.0, "1/s²"),
        ki: pd.f64_in("ki", 0.0003, 0.0, 100.0, "1/s³"),
        kd: pd.f64_in("kd", 0.35, 0.0, 100.0, "1/s"),
    };
    pd.finish();

    let ds = root.section("disturbance");
    let kind_word = ds.choice(
        "kind",
        "uniform",
        &[
            ("none", "none"),
            ("uniform", "uniform"),
            ("adhesion", "adhesion"),
            ("replay", "replay"),
        ],
    );
    let rho = ds.f64_in("rho", 1.0, 0.0, 100.0, "(actual/design bound)");
    let correlation_s = ds.f64_in("adhesion_correlation_s", 20.0, 0.01, 1.0e5, "s");
    let replay = if ds.has("replay_file") {
        Some(ds.string_or("replay_file", ""))
    } else {
        None
    };
    let disturb_leader = ds.bool_or("disturb_leader", true);
    let kind = match kind_word {
        "none" => DisturbanceKind::None,
        "adhesion" => DisturbanceKind::Adhesion { correlation_s },
        "replay" => match &replay {
            Some(f) => {
                let file = resolve(path, f);
                if !file.is_file() {
                    ds.error(
                        "replay_file",
                        format!("\"{f}\""),
                        format!("no such file ({})", file.display()),
                    );
                }
                DisturbanceKind::Replay { file }
            }
            None => {
                ds.error(
                    "replay_file",
                    "",
                    "is missing: kind = \"replay\" needs a CSV file of w per step and train",
                );
                DisturbanceKind::None
            }
        },
        _ => DisturbanceKind::Uniform,
    };
    ds.finish();
    let disturbance = DisturbanceSettings {
        kind,
        rho,
        disturb_leader,
    };

    let fl = root.section("faults");
    let steps = fl.f64_array(
        "solver_failure_steps",
        &[],
        (0, 100_000),
        0.0,
        1e9,
        "(step numbers)",
    );
    let starts = fl.f64_array("blackout_start_s", &[], (0, 1000), 0.0, 1e7, "s");
    let lengths = fl.f64_array("blackout_duration_s", &[], (0, 1000), 0.0, 1e7, "s");
    if starts.len() != lengths.len() {
        fl.error(
            "blackout_duration_s",
            format!("{lengths:?}"),
            format!(
                "must have one entry per blackout_start_s ({} given)",
                starts.len()
            ),
        );
    }
    let drop_start = fl.f64_opt("adhesion_drop_start_s", 0.0, 1e7, "s");
    let drop_len = fl.f64_in("adhesion_drop_duration_s", 10.0, 0.0, 1e7, "s");
    let drop_factor = fl.f64_in("adhesion_drop_factor", 0.5, 0.0, 1.0, "(μ'/μ0)");
    let faults = FaultSettings {
        solver_failure_steps: steps.iter().map(|&s| s as u64).collect(),
        solver_failure_rate: fl.f64_in("solver_failure_rate", 0.0, 0.0, 1.0, "(probability)"),
        message_loss_rate: fl.f64_in("message_loss_rate", 0.0, 0.0, 1.0, "(probability)"),
        message_delay_steps: fl.u64_in("message_delay_steps", 0, 0, 1000),
        blackouts_s: starts
            .iter()
            .copied()
            .zip(lengths.iter().copied())
            .collect(),
        safe_mode_after_s: fl.f64_in("safe_mode_after_s", 5.0, 0.0, 1e6, "s"),
        adhesion_drop: drop_start.map(|s| (s, drop_len, drop_factor)),
    };
    fl.finish();
    if steps.iter().any(|s| s.fract() != 0.0) {
        fl.error(
            "solver_failure_steps",
            format!("{steps:?}"),
            "must hold whole step numbers",
        );
    }

    let pt = root.section("plant");
    let plant = PlantSettings {
        substep_s: pt.f64_in("substep_s", 0.1, 1e-4, 0.1, "s"),
    };
    pt.finish();

    let mt = root.section("metrics");
    let metrics = MetricsSettings {
        steady_state_start_s: mt.f64_in("steady_state_start_s", 60.0, 0.0, 1e7, "s"),
    };
    mt.finish();
    if metrics.steady_state_start_s >= duration_s {
        mt.error(
            "steady_state_start_s",
            metrics.steady_state_start_s,
            format!("must be below scenario.duration_s ({duration_s} s): the statistics window would be empty"),
        );
    }
    root.finish();

    // Track.
    let track_name = track_name?;
    let track_file = resolve(path, &track_name);
    let track = match load_track_csv(&track_file) {
        Ok(t) => t,
        Err(errs) => {
            sc.error(
                "track_file",
                format!("\"{track_name}\""),
                format!(
                    "the track file could not be loaded:\n  {}",
                    errs.to_string().replace('\n', "\n  ")
                ),
            );
            return None;
        }
    };

    let v_lim_max = track
        .segments()
        .iter()
        .map(|s| kmh_to_mps(s.speed_limit_kmh))
        .fold(0.0, f64::max);
    let eta_speed_range = if range_kind == 0 {
        EtaSpeedRange::Full {
            v_lim_mps: v_lim_max,
        }
    } else {
        EtaSpeedRange::Band {
            lo_mps: kmh_to_mps(band[0]),
            hi_mps: kmh_to_mps(band[1]),
        }
    };

    // Geometry against the track.
    let gap = time_headway_s * initial_speed_mps + standstill_spacing_m + train_length_m;
    let needed_behind =
        train.length_m() + (trains as f64 - 1.0) * gap + initial_spacing_error_m.abs() + 10.0;
    let leader_start_m = leader_start.unwrap_or(track.start_m() + needed_behind + 100.0);
    if leader_start_m - needed_behind < track.start_m() {
        pl.error(
            "leader_start_m",
            leader_start_m,
            format!(
                "the platoon's last train would start off the track: the leader must start at least {:.1} m into it (track starts at {:.1} m)",
                needed_behind,
                track.start_m()
            ),
        );
    }
    let preview = v_lim_max * horizon_steps as f64 * sampling_time_s * 1.5 + 200.0;
    let reach = leader_start_m + v_lim_max * duration_s + preview;
    if reach > track.end_m() {
        sc.error(
            "duration_s",
            duration_s,
            format!(
                "too long for the track: at up to {:.0} km/h the leader and its preview would reach {:.0} m, past the end of the track at {:.0} m (at most {:.0} s fit)",
                v_lim_max * 3.6,
                reach,
                track.end_m(),
                ((track.end_m() - preview - leader_start_m) / v_lim_max).max(0.0)
            ),
        );
    }

    Some(Scenario {
        name,
        description,
        source: path.to_path_buf(),
        track_file,
        track,
        seed,
        duration_s,
        condition,
        train,
        locomotive,
        adhesion: AdhesionSettings {
            curves,
            actual_min_factor,
            eta_speed_range,
        },
        platoon: PlatoonSettings {
            trains,
            initial_speed_mps,
            initial_speed_error_mps,
            initial_spacing_error_m,
            standstill_spacing_m,
            safety_margin_m,
            time_headway_s,
            train_length_m,
            leader_start_m,
        },
        leader,
        control,
        pid,
        disturbance,
        faults,
        plant,
        metrics,
    })
}

/// A traction or braking table section.
fn characteristic(
    s: &Section,
    default: Characteristic,
    v: &[f64],
    f: &[f64],
    p: f64,
) -> Characteristic {
    let speeds = s.f64_array("speed_kmh", v, (1, 1000), 0.0, 1000.0, "km/h");
    let forces = s.f64_array("force_kn", f, (1, 1000), 0.0, 1.0e5, "kN");
    let power = s.f64_in("power_kw", p, 0.0, 1.0e6, "kW");
    s.finish();
    let c = Characteristic::from_table(
        &speeds,
        &forces,
        if power > 0.0 { Some(power) } else { None },
    );
    match c.check() {
        Ok(()) => c,
        Err(msg) => {
            s.error("speed_kmh", format!("{speeds:?}"), msg);
            default
        }
    }
}

/// A path relative to the scenario file's folder.
fn resolve(scenario: &Path, name: &str) -> PathBuf {
    let p = Path::new(name);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        scenario.parent().unwrap_or(Path::new(".")).join(p)
    }
}
