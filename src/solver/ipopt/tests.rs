use super::*;

const ALL_CODES: [i32; 19] = [
    0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199,
];

#[test]
fn every_ipopt_code_maps_to_a_distinct_known_status() {
    let statuses: Vec<SolveStatus> = ALL_CODES
        .iter()
        .map(|&c| SolveStatus::from_code(c))
        .collect();
    for (status, &code) in statuses.iter().zip(&ALL_CODES) {
        assert!(
            !matches!(status, SolveStatus::Unknown(_)),
            "code {code} unmapped"
        );
        assert_eq!(status.code(), code, "{status:?} round trip");
    }
    for (i, a) in statuses.iter().enumerate() {
        for b in &statuses[i + 1..] {
            assert_ne!(a, b);
        }
    }
}

#[test]
fn status_mapping_matches_ipopt_names() {
    use SolveStatus::*;
    let expected = [
        (0, Optimal, "Solve_Succeeded"),
        (1, Acceptable, "Solved_To_Acceptable_Level"),
        (2, InfeasibleProblemDetected, "Infeasible_Problem_Detected"),
        (
            3,
            SearchDirectionTooSmall,
            "Search_Direction_Becomes_Too_Small",
        ),
        (4, DivergingIterates, "Diverging_Iterates"),
        (5, UserRequestedStop, "User_Requested_Stop"),
        (6, FeasiblePointFound, "Feasible_Point_Found"),
        (-1, MaximumIterationsExceeded, "Maximum_Iterations_Exceeded"),
        (-2, RestorationFailed, "Restoration_Failed"),
        (-3, ErrorInStepComputation, "Error_In_Step_Computation"),
        (-4, MaximumCpuTimeExceeded, "Maximum_CpuTime_Exceeded"),
        (
            -10,
            NotEnoughDegreesOfFreedom,
            "Not_Enough_Degrees_Of_Freedom",
        ),
        (-11, InvalidProblemDefinition, "Invalid_Problem_Definition"),
        (-12, InvalidOption, "Invalid_Option"),
        (-13, InvalidNumberDetected, "Invalid_Number_Detected"),
        (-100, UnrecoverableException, "Unrecoverable_Exception"),
        (-101, NonIpoptExceptionThrown, "NonIpopt_Exception_Thrown"),
        (-102, InsufficientMemory, "Insufficient_Memory"),
        (-199, InternalError, "Internal_Error"),
    ];
    for (code, status, name) in expected {
        assert_eq!(SolveStatus::from_code(code), status);
        assert_eq!(status.ipopt_name(), name);
    }
}

#[test]
fn only_optimal_and_acceptable_are_success() {
    for code in ALL_CODES {
        let status = SolveStatus::from_code(code);
        assert_eq!(status.is_success(), code == 0 || code == 1, "{status:?}");
    }
    assert!(!SolveStatus::from_code(42).is_success());
}

#[test]
fn unknown_code_round_trips() {
    assert_eq!(SolveStatus::from_code(42), SolveStatus::Unknown(42));
    assert_eq!(SolveStatus::Unknown(42).code(), 42);
    assert_eq!(
        SolveStatus::from_code(-7).to_string(),
        "unknown Ipopt status -7"
    );
    assert_eq!(SolveStatus::Optimal.to_string(), "Solve_Succeeded (0)");
}

#[test]
fn default_settings_are_valid_and_quiet() {
    let settings = IpoptSettings::default();
    settings.validate().unwrap();
    let options = settings.ipopt_options(false);
    assert!(options.contains(&("print_level".to_string(), IpoptOption::Int(0))));
    assert!(options.contains(&("sb".to_string(), IpoptOption::Str("yes".to_string()))));
    assert!(options.contains(&(
        "hessian_approximation".to_string(),
        IpoptOption::Str("limited-memory".to_string())
    )));
    assert!(!options.iter().any(|(k, _)| k == "nlp_scaling_method"));
}

#[test]
fn problem_scaling_selects_user_scaling_unless_overridden() {
    let mut settings = IpoptSettings::default();
    let user = (
        "nlp_scaling_method".to_string(),
        IpoptOption::Str("user-scaling".to_string()),
    );
    assert!(settings.ipopt_options(true).contains(&user));
    settings.nlp_scaling_method = Some(NlpScalingMethod::None);
    let options = settings.ipopt_options(true);
    assert!(!options.contains(&user));
    assert!(options.contains(&(
        "nlp_scaling_method".to_string(),
        IpoptOption::Str("none".to_string())
    )));
}

#[test]
fn setting_an_option_again_replaces_it() {
    let s = IpoptSettings::default()
        .with_int_option("mumps_pivot_order", 2)
        .with_str_option("mu_oracle", "loqo")
        .with_int_option("mumps_pivot_order", 3);
    assert_eq!(
        s.extra_options,
        vec![
            ("mu_oracle".to_string(), IpoptOption::Str("loqo".into())),
            ("mumps_pivot_order".to_string(), IpoptOption::Int(3)),
        ]
    );
}

#[test]
fn extra_options_come_last() {
    let settings = IpoptSettings::default().with_num_option("tol", 1e-3);
    let options = settings.ipopt_options(false);
    assert_eq!(
        options.last().unwrap(),
        &("tol".to_string(), IpoptOption::Num(1e-3))
    );
}

fn invalid_name(settings: &IpoptSettings) -> String {
    match settings.validate() {
        Err(SolverError::InvalidOption { name, .. }) => name,
        other => panic!("expected InvalidOption, got {other:?}"),
    }
}

#[test]
fn validation_names_the_bad_setting() {
    let base = IpoptSettings::default;
    assert_eq!(
        invalid_name(&IpoptSettings {
            tol: -1.0,
            ..base()
        }),
        "tol"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            tol: f64::NAN,
            ..base()
        }),
        "tol"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            constr_viol_tol: 0.0,
            ..base()
        }),
        "constr_viol_tol"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            acceptable_tol: f64::INFINITY,
            ..base()
        }),
        "acceptable_tol"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            max_cpu_time: -5.0,
            ..base()
        }),
        "max_cpu_time"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            max_iter: u32::MAX,
            ..base()
        }),
        "max_iter"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            print_level: 13,
            ..base()
        }),
        "print_level"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            file_print_level: -1,
            ..base()
        }),
        "file_print_level"
    );
    assert_eq!(
        invalid_name(&IpoptSettings {
            linear_solver: String::new(),
            ..base()
        }),
        "linear_solver"
    );
    assert_eq!(
        invalid_name(&base().with_num_option("bound_push", f64::NAN)),
        "bound_push"
    );
    assert_eq!(
        invalid_name(&base().with_str_option("hessian_approximation", "exact")),
        "hessian_approximation"
    );
    assert_eq!(invalid_name(&base().with_str_option("a\0b", "x")), "a\0b");
    // The Hessian mode is a typed setting, not a free-form option.
    assert_eq!(
        invalid_name(&base().with_str_option("hessian_approximation", "limited-memory")),
        "hessian_approximation"
    );
    IpoptSettings {
        limited_memory: true,
        ..base()
    }
    .validate()
    .unwrap();
}

#[test]
fn error_messages_name_the_culprit() {
    let e = SolverError::OptionRejected {
        name: "no_such_option".into(),
        value: "1".into(),
    };
    assert!(e.to_string().contains("`no_such_option`"));
    let e = SolverError::InvertedVariableBounds {
        index: 3,
        lower: 2.0,
        upper: 1.0,
    };
    assert!(e.to_string().contains("variable 3"));
}
