//! The rustdds transport on loopback: two participants in one process exchange LowState (robot →
//! controller) and LowCmd (controller → robot). Checks that what arrives is the sent value, that
//! the payload on the wire is byte for byte our CDR (read back with a raw-bytes reader), that the
//! CRCs stay valid, and the "other publishers on rt/lowcmd" count.
//!
//! Each test uses its own domain id, `42 + pid % 100 + offset`, so parallel runs do not meet;
//! discovery on loopback takes about a second, and every wait gives up after 10 s.
#![cfg(feature = "dds")]

use std::thread::sleep;
use std::time::{Duration, Instant};

use haic_deploy::dds::{DdsConfig, DdsTransport, HgCdrAdapter, NetworkSelect, RobotSideTransport};
use haic_deploy::transport::{TOPIC_LOWCMD, TOPIC_LOWSTATE};
use haic_deploy::{
    DeployError, ImuState, LowCmd, LowState, MotorCmd, MotorState, RobotTransport, Transport,
};
use rustdds::no_key::{DataReader, Decode, DefaultDecoder, DeserializerAdapter};
use rustdds::{DomainParticipantBuilder, RepresentationIdentifier, TopicKind};

const WAIT: Duration = Duration::from_secs(10);

fn domain(offset: u16) -> u16 {
    42 + (std::process::id() % 100) as u16 + offset
}

/// Polls `f` every 10 ms until it returns `Some` or [`WAIT`] passes.
fn wait_for<T>(what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            t0.elapsed() < WAIT,
            "timed out after {WAIT:?} waiting for {what}"
        );
        sleep(Duration::from_millis(10));
    }
}

fn sample_cmd() -> LowCmd {
    let mut c = LowCmd {
        mode_pr: 0,
        mode_machine: 5,
        ..Default::default()
    };
    for (k, m) in c.motor_cmd.iter_mut().enumerate() {
        let f = k as f32;
        *m = MotorCmd {
            mode: 1,
            q: 0.1 * f - 1.0,
            dq: -0.01 * f,
            tau: 0.5 * f,
            kp: 40.0 + f,
            kd: 1.0 + 0.1 * f,
            reserve: k as u32,
        };
    }
    c.reserve = [1, 2, 3, 4];
    c.set_crc();
    c
}

fn sample_state() -> LowState {
    let mut s = LowState {
        version: [1, 2],
        mode_pr: 0,
        mode_machine: 5,
        tick: 987_654,
        ..Default::default()
    };
    s.imu_state = ImuState {
        quaternion: [0.99, 0.01, -0.02, 0.03],
        gyroscope: [0.1, -0.2, 0.3],
        accelerometer: [0.0, 0.1, 9.81],
        rpy: [0.02, -0.04, 0.06],
        temperature: 37,
    };
    for (k, m) in s.motor_state.iter_mut().enumerate() {
        let f = k as f32;
        *m = MotorState {
            mode: 1,
            q: 0.02 * f,
            dq: -0.3 * f,
            ddq: f,
            tau_est: -1.5 * f,
            temperature: [40 + k as i16, 41],
            vol: 48.0,
            sensor: [k as u32, 7],
            motorstate: 0,
            reserve: [0, 0, 0, k as u32],
        };
    }
    s.wireless_remote[2] = 0x04; // start held
    s.set_crc();
    s
}

/// A sample type that keeps the raw payload and its encapsulation id, to see the wire bytes.
struct Raw {
    rep: [u8; 2],
    payload: Vec<u8>,
}
struct RawAdapter;
#[derive(Clone)]
struct RawDecoder;

impl DeserializerAdapter<Raw> for RawAdapter {
    type Error = DeployError;
    type Decoded = Raw;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }
    fn transform_decoded(d: Raw) -> Raw {
        d
    }
}
impl<'de> Decode<'de, Raw> for RawDecoder {
    type Error = DeployError;
    fn decode_bytes(self, b: &'de [u8], enc: RepresentationIdentifier) -> Result<Raw, DeployError> {
        Ok(Raw {
            rep: enc.to_bytes(),
            payload: b.to_vec(),
        })
    }
}
impl DefaultDecoder<Raw> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

#[test]
fn state_and_cmd_cross_dds_unchanged_with_valid_crcs() {
    let cfg = DdsConfig::loopback(domain(0));
    let mut robot = RobotSideTransport::robot(&cfg).unwrap();
    let mut ctl = DdsTransport::controller(&cfg).unwrap();
    assert_eq!(robot.domain_id(), cfg.domain_id);

    // A third participant that only listens to rt/lowstate and rt/lowcmd and keeps raw payloads.
    let spy = DomainParticipantBuilder::new(cfg.domain_id)
        .with_only_networks([std::net::IpAddr::from([127, 0, 0, 1])])
        .build()
        .unwrap();
    let rq = cfg.reader_qos();
    let sub = spy.create_subscriber(&rq).unwrap();
    let mut raw_readers: Vec<DataReader<Raw, RawAdapter>> = [
        (TOPIC_LOWSTATE, "unitree_hg::msg::dds_::LowState_"),
        (TOPIC_LOWCMD, "unitree_hg::msg::dds_::LowCmd_"),
    ]
    .iter()
    .map(|&(topic, ty)| {
        let t = spy
            .create_topic(topic.into(), ty.into(), &rq, TopicKind::NoKey)
            .unwrap();
        sub.create_datareader_no_key::<Raw, RawAdapter>(&t, Some(rq.clone()))
            .unwrap()
    })
    .collect();

    let state = sample_state();
    let cmd = sample_cmd();
    assert!(state.crc_valid() && cmd.crc == cmd.compute_crc());

    let (mut got_state, mut got_cmd) = (LowState::default(), LowCmd::default());
    let (mut have_state, mut have_cmd) = (false, false);
    let mut raw: [Option<Raw>; 2] = [None, None];
    wait_for("both directions and the raw spy", || {
        robot.publish_state(&state).unwrap();
        ctl.publish(&cmd).unwrap();
        have_state |= ctl.poll_state(&mut got_state).unwrap();
        have_cmd |= robot.poll_cmd(&mut got_cmd).unwrap();
        for (slot, r) in raw.iter_mut().zip(raw_readers.iter_mut()) {
            while let Ok(Some(s)) = r.take_next_sample() {
                *slot = Some(s.into_value());
            }
        }
        (have_state && have_cmd && raw.iter().all(Option::is_some)).then_some(())
    });

    assert_eq!(got_state, state, "LowState arrives unchanged");
    assert!(got_state.crc_valid(), "LowState CRC valid after the trip");
    assert_eq!(got_cmd, cmd, "LowCmd arrives unchanged");
    assert_eq!(
        got_cmd.crc,
        got_cmd.compute_crc(),
        "LowCmd CRC valid after the trip"
    );
    assert_eq!(ctl.decode_errors() + robot.decode_errors(), 0);
    assert!(ctl.received() >= 1 && robot.received() >= 1 && ctl.published() >= 1);

    // The wire: CDR_LE encapsulation, then exactly our hand-written payload.
    let [rs, rc] = raw.map(Option::unwrap);
    assert_eq!(rs.rep, [0x00, 0x01], "CDR_LE");
    assert_eq!(rc.rep, [0x00, 0x01], "CDR_LE");
    assert_eq!(rs.payload.len(), 2088);
    assert_eq!(rc.payload.len(), 1000);
    assert_eq!(
        rs.payload[..],
        state.to_cdr()[4..],
        "LowState payload byte-exact"
    );
    assert_eq!(
        rc.payload[..],
        cmd.to_cdr()[4..],
        "LowCmd payload byte-exact"
    );
}

#[test]
fn other_publishers_on_lowcmd_are_counted_but_not_our_own() {
    let cfg = DdsConfig {
        discovery_scan_polls: 1,
        ..DdsConfig::loopback(domain(1))
    };
    let mut ctl = DdsTransport::controller(&cfg).unwrap();
    let mut robot = RobotSideTransport::robot(&cfg).unwrap();
    let mut scratch = LowState::default();
    // Wait until the controller has discovered the robot (its rt/lowstate writer): from then on
    // its discovery database is populated, and still no other writer is on rt/lowcmd.
    wait_for(
        "controller discovers the robot's rt/lowstate writer",
        || {
            robot.publish_state(&sample_state()).unwrap();
            ctl.poll_state(&mut scratch).unwrap();
            (ctl.discovered_peer_writers() == 1).then_some(())
        },
    );
    ctl.refresh_discovery();
    assert_eq!(
        ctl.other_publishers(),
        0,
        "our own rt/lowcmd writer is not counted"
    );

    // A second controller appears.
    let _intruder = DdsTransport::controller(&cfg).unwrap();
    let n = wait_for("the intruder's rt/lowcmd writer", || {
        ctl.poll_state(&mut scratch).unwrap(); // refreshes every poll (discovery_scan_polls 1)
        (ctl.other_publishers() > 0).then(|| ctl.other_publishers())
    });
    assert_eq!(n, 1);
    // The robot side counts writers on its own outgoing topic, rt/lowstate: none but its own.
    robot.refresh_discovery();
    assert_eq!(robot.other_writers(), 0);
    assert!(
        robot.discovered_peer_writers() >= 2,
        "robot sees both rt/lowcmd writers"
    );
}

#[test]
fn network_selection_and_config_checks() {
    let lo = NetworkSelect::Interface("lo".into())
        .resolve()
        .unwrap()
        .unwrap();
    assert!(
        lo.contains(&std::net::IpAddr::from([127, 0, 0, 1])),
        "{lo:?}"
    );
    assert!(NetworkSelect::Interface("no-such-if0".into())
        .resolve()
        .is_err());
    assert!(NetworkSelect::Addresses(vec![]).resolve().is_err());
    assert_eq!(NetworkSelect::All.resolve().unwrap(), None);
    assert_eq!(
        DdsConfig::default().domain_id,
        0,
        "the real robot's domain (note §1.2)"
    );
    assert!(DdsConfig {
        domain_id: 233,
        ..Default::default()
    }
    .validate()
    .is_err());
    assert!(DdsConfig {
        discovery_scan_polls: 0,
        ..Default::default()
    }
    .validate()
    .is_err());
    let e = DdsTransport::controller(&DdsConfig {
        network: NetworkSelect::Interface("no-such-if0".into()),
        ..Default::default()
    });
    assert!(matches!(
        e,
        Err(DeployError::Config {
            field: "network",
            ..
        })
    ));
}

#[test]
fn adapter_decodes_our_payload_and_rejects_short_or_parameter_list_input() {
    let s = sample_state();
    let le = s.to_cdr();
    let dec = || <HgCdrAdapter<LowState> as DefaultDecoder<LowState>>::DECODER;
    assert_eq!(
        dec()
            .decode_bytes(&le[4..], RepresentationIdentifier::CDR_LE)
            .unwrap(),
        s
    );
    let short = dec().decode_bytes(&le[4..100], RepresentationIdentifier::CDR_LE);
    assert!(
        matches!(
            short,
            Err(DeployError::CdrTooShort {
                needed: 2092,
                got: 100,
                ..
            })
        ),
        "{short:?}"
    );
    let pl = dec().decode_bytes(&le[4..], RepresentationIdentifier::PL_CDR_LE);
    assert!(
        matches!(pl, Err(DeployError::CdrEncapsulation { .. })),
        "{pl:?}"
    );
}
