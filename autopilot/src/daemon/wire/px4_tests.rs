//! Tests of `px4`: modes, bytewise parameters and mission numbers both ways.

use mavlink::dialects::common::{MavMissionType, MavParamType};

use super::*;

const SYS: u8 = 1;

fn command_long(command: MavCmd, p: [f32; 3]) -> MavMessage {
    MavMessage::COMMAND_LONG(mav::COMMAND_LONG_DATA {
        target_system: SYS,
        target_component: 1,
        command,
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: f32::NAN,
        param5: f32::NAN,
        param6: f32::NAN,
        param7: f32::NAN,
        confirmation: 0,
    })
}

fn command_of(msg: &MavMessage) -> Command {
    match decode(msg, SYS, 1) {
        Some(GcsInput::Command(c)) => c.command,
        other => panic!("not a command: {other:?}"),
    }
}

#[test]
fn every_mode_round_trips_and_names_as_px4_does() {
    for m in FlightMode::ALL {
        let (main, sub) = px4_mode(m);
        assert_eq!(mode_of(main, sub), Some(m), "{m:?}");
        assert_eq!(custom_mode(m), u32::from(main) << 16 | u32::from(sub) << 24);
    }
    // MAVSDK's start_mission, hold, return_to_launch and land, as it sends them.
    assert_eq!(custom_mode(FlightMode::Auto), 0x0404_0000);
    assert_eq!(mode_of(4, 3), Some(FlightMode::PosHold));
    assert_eq!(mode_of(3, 0), Some(FlightMode::PosHold), "POSCTL");
    assert_eq!(mode_of(4, 6), Some(FlightMode::Surface));
    assert_eq!(mode_of(4, 5), Some(FlightMode::Rtl));
    assert_eq!(mode_of(4, 2), None, "AUTO.TAKEOFF");
    assert_eq!(mode_of(5, 0), None, "ACRO");
}

#[test]
fn do_set_mode_takes_main_and_sub_modes() {
    let mode = MavCmd::MAV_CMD_DO_SET_MODE;
    // MAVSDK's start_mission: DO_SET_MODE(CUSTOM | ARMED, AUTO, MISSION).
    assert_eq!(
        command_of(&command_long(mode, [129.0, 4.0, 4.0])),
        Command::SetMode {
            custom_mode: Some(FlightMode::Auto.custom_mode())
        }
    );
    assert_eq!(
        command_of(&command_long(mode, [1.0, 7.0, f32::NAN])),
        Command::SetMode {
            custom_mode: Some(FlightMode::Stabilize.custom_mode())
        }
    );
    let refused = command_of(&command_long(mode, [1.0, 4.0, 2.0]));
    let Command::Malformed { command, bad } = refused else {
        panic!("{refused:?}");
    };
    assert_eq!(
        (command.as_str(), bad.param, bad.value),
        ("DO_SET_MODE", 3, 2.0)
    );
    assert!(bad.expected.contains("AUTO 4 with LOITER 3"));
    assert!(matches!(
        command_of(&command_long(mode, [1.0, 9.0, 0.0])),
        Command::Malformed {
            bad: BadParam { param: 2, .. },
            ..
        }
    ));
}

#[test]
fn an_unused_nan_is_the_default_where_it_can_mean_nothing_else() {
    let arm = command_of(&command_long(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, f32::NAN, f32::NAN],
    ));
    assert_eq!(
        arm,
        Command::ArmDisarm {
            arm: true,
            force: false
        }
    );
    let disarm = command_of(&command_long(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [0.0, f32::NAN, f32::NAN],
    ));
    assert_eq!(
        disarm,
        Command::ArmDisarm {
            arm: false,
            force: false
        }
    );
    // param1 NaN is no arm or disarm at all: refused as on any link.
    let nan = command_of(&command_long(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [f32::NAN; 3],
    ));
    assert!(matches!(
        nan,
        Command::Malformed {
            bad: BadParam { param: 1, .. },
            ..
        }
    ));
    let current = command_of(&command_long(
        MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
        [0.0, f32::NAN, f32::NAN],
    ));
    assert_eq!(
        current,
        Command::SetMissionCurrent {
            seq: Some(1),
            reset: false
        }
    );
}

#[test]
fn set_mode_takes_the_union_and_refuses_what_it_is_not() {
    let set = |custom_mode| {
        decode(
            &MavMessage::SET_MODE(mav::SET_MODE_DATA {
                custom_mode,
                target_system: SYS,
                base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            }),
            SYS,
            1,
        )
    };
    assert!(matches!(
        set(0x0404_0000),
        Some(GcsInput::SetMode {
            custom_mode: 3,
            custom: true,
            ..
        })
    ));
    assert!(matches!(
        set(0x0504_0000),
        Some(GcsInput::SetMode { custom_mode: 6, .. })
    ));
    assert!(matches!(
        set(16),
        Some(GcsInput::Malformed {
            message: "SET_MODE",
            ..
        })
    ));
}

#[test]
fn integer_parameters_are_bytewise_both_ways() {
    let set = MavMessage::PARAM_SET(mav::PARAM_SET_DATA {
        param_value: f32::from_le_bytes(3i32.to_le_bytes()),
        target_system: SYS,
        target_component: 1,
        param_id: "FS_GCS_ACTION".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_INT32,
    });
    assert!(matches!(
        decode(&set, SYS, 1),
        Some(GcsInput::ParamSet { value: 3.0, .. })
    ));
    assert_eq!(
        from_bytewise(
            f32::from_le_bytes([200, 0, 0, 0]),
            MavParamType::MAV_PARAM_TYPE_UINT8
        ),
        200.0
    );
    assert_eq!(
        from_bytewise(
            f32::from_le_bytes([0xff, 0xff, 0, 0]),
            MavParamType::MAV_PARAM_TYPE_INT16
        ),
        -1.0
    );
    assert_eq!(from_bytewise(2.5, MavParamType::MAV_PARAM_TYPE_REAL32), 2.5);
    let mut value = MavMessage::PARAM_VALUE(mav::PARAM_VALUE_DATA {
        param_value: -7.0,
        param_type: MavParamType::MAV_PARAM_TYPE_INT32,
        ..Default::default()
    });
    adapt(&mut value);
    let MavMessage::PARAM_VALUE(v) = value else {
        unreachable!()
    };
    assert_eq!(i32::from_le_bytes(v.param_value.to_le_bytes()), -7);
}

#[test]
fn mission_numbers_shift_by_the_home() {
    let count = MavMessage::MISSION_COUNT(mav::MISSION_COUNT_DATA {
        count: 2,
        target_system: SYS,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        ..Default::default()
    });
    assert!(matches!(
        decode(&count, SYS, 1),
        Some(GcsInput::Mission(In::Count {
            count: 2,
            numbering: Numbering::FromZero,
            ..
        }))
    ));
    let current = MavMessage::MISSION_SET_CURRENT(mav::MISSION_SET_CURRENT_DATA {
        seq: 0,
        target_system: SYS,
        target_component: 1,
    });
    assert!(matches!(
        decode(&current, SYS, 1),
        Some(GcsInput::MissionSetCurrent { seq: 1 })
    ));
    assert_eq!(
        command_of(&command_long(
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
            [1.0, 0.0, 0.0]
        )),
        Command::SetMissionCurrent {
            seq: Some(2),
            reset: false
        }
    );
    let mut cur = MavMessage::MISSION_CURRENT(mav::MISSION_CURRENT_DATA {
        seq: 2,
        total: 3,
        ..Default::default()
    });
    adapt(&mut cur);
    assert!(matches!(cur, MavMessage::MISSION_CURRENT(m) if (m.seq, m.total) == (1, 2)));
}

#[test]
fn heartbeat_says_px4_and_its_mode() {
    let mut hb = MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
        custom_mode: FlightMode::Guided.custom_mode(),
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        ..Default::default()
    });
    adapt(&mut hb);
    let MavMessage::HEARTBEAT(h) = hb else {
        unreachable!()
    };
    assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_PX4);
    assert_eq!(h.custom_mode, 6 << 16, "OFFBOARD");
}
