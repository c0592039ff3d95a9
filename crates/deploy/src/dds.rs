//! The real DDS link to a Unitree G1 (or to a simulator speaking the same topics), on the pure-Rust
//! DDS implementation `rustdds` 0.15.1. Feature `dds` (on by default).
//!
//! **What goes on the wire** (note §1.2–§1.6, §2, §5):
//!
//! | topic | type name | our side | QoS |
//! |---|---|---|---|
//! | `rt/lowcmd` | `unitree_hg::msg::dds_::LowCmd_` | controller writes, robot reads | writer RELIABLE (max blocking 100 ms) / KEEP_LAST 1; reader BEST_EFFORT / KEEP_LAST 1 |
//! | `rt/lowstate` | `unitree_hg::msg::dds_::LowState_` | robot writes, controller reads | same |
//!
//! Both topics are key-less (`TopicKind::NoKey`); durability VOLATILE (rustdds' default). These are
//! the CycloneDDS 0.10.2 defaults the Python SDK runs with (note §1.4), and the combination the
//! note's interop test (§5) ran between rustdds 0.15.1 and CycloneDDS 0.10.2.
//!
//! **Payload.** The sample types are [`LowCmd`] / [`LowState`] themselves; [`HgCdrAdapter`] is the
//! rustdds serializer/deserializer adapter that writes and reads them with this crate's hand-written
//! CDR ([`crate::cdr`]): rustdds writes the 4-byte encapsulation header (`00 01 00 00` = CDR_LE)
//! from [`HgCdrAdapter::output_encoding`] and the adapter supplies the payload, so a sample on the
//! wire is byte for byte [`LowCmd::to_cdr`] / [`LowState::to_cdr`]. Input may be CDR_LE or CDR_BE.
//!
//! **Domain.** [`DdsConfig::domain_id`] defaults to 0, the real robot (note §1.2); the default
//! unitree_mujoco uses 1, and our sim bridge takes whatever it is given.
//!
//! **Network interface.** rustdds cannot bind to an interface by name; it can restrict the
//! interfaces it uses for multicast and advertises in discovery to a set of IP addresses
//! (`DomainParticipantBuilder::with_only_networks`; unicast sockets still bind to the wildcard
//! address). [`NetworkSelect`] takes either addresses or an interface name (`eth0`, `enp3s0`,
//! `lo`), which is resolved to that interface's addresses when the participant is made.
//!
//! **Other publishers.** [`DdsEndpoint::other_writers`] counts the writers on the endpoint's
//! *outgoing* topic that rustdds' discovery database knows (`discovered_writers`), minus those of
//! our own participant. On the controller side that is "someone else is commanding `rt/lowcmd`"
//! (unitree_rl_lab `main.cpp`, note §1.7). Listing the discovery database allocates, so the count
//! is refreshed every [`DdsConfig::discovery_scan_polls`] polls and cached in between.
//!
//! **Delivery.** [`DdsEndpoint::delivery_now`] tells what is known of the delivery of the samples
//! written so far: the remote readers of the outgoing topic, how many of them are RELIABLE, and
//! whether those have acknowledged everything (rustdds' `wait_for_acknowledgments`). Only a
//! reliable reader acknowledges; against a best-effort one (the SDKs' default) delivery is never
//! known, and the deploy loop's stop sequence falls back on repetition (see `crate::runner`).
//!
//! **Allocation.** This module adds one `Vec` per published sample (the payload handed to rustdds as
//! `Bytes`); rustdds itself allocates per write and per received sample. The allocation-free
//! guarantee of the tick path holds for the FSM and the loopback, not over DDS.

use std::marker::PhantomData;
use std::net::IpAddr;
use std::time::Duration;

use rustdds::no_key::{
    DataReader, DataWriter, Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter,
};
use rustdds::policy::{Durability, History, Reliability};
use rustdds::{
    DomainParticipant, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder, RTPSEntity,
    RepresentationIdentifier, TopicKind,
};

use crate::cdr::{self, Encode};

use crate::hg::{LowCmd, LowState};
use crate::transport::{Delivery, RobotTransport, Transport, TOPIC_LOWCMD, TOPIC_LOWSTATE};
use crate::DeployError;
/// The rustdds version this module is built on, for callers that need its types.
pub use rustdds;

/// Which local network interfaces the participant uses.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum NetworkSelect {
    /// All interfaces (rustdds' default).
    #[default]
    All,
    /// Only interfaces with these addresses (e.g. `127.0.0.1` for loopback-only tests).
    Addresses(Vec<IpAddr>),
    /// The interface of this name (as `ip link` shows it), resolved to its IPv4 and IPv6 addresses.
    Interface(String),
}

impl NetworkSelect {
    /// The address filter handed to rustdds; `None` for [`NetworkSelect::All`].
    pub fn resolve(&self) -> Result<Option<Vec<IpAddr>>, DeployError> {
        match self {
            NetworkSelect::All => Ok(None),
            NetworkSelect::Addresses(a) if a.is_empty() => Err(DeployError::Config {
                field: "network",
                reason: "empty address list".into(),
            }),
            NetworkSelect::Addresses(a) => Ok(Some(a.clone())),
            NetworkSelect::Interface(name) => {
                let ifaces = netdev::get_interfaces();
                let Some(i) = ifaces.iter().find(|i| &i.name == name) else {
                    let known: Vec<&str> = ifaces.iter().map(|i| i.name.as_str()).collect();
                    return Err(DeployError::Config {
                        field: "network",
                        reason: format!("no network interface named `{name}` (have {known:?})"),
                    });
                };
                let addrs: Vec<IpAddr> = i
                    .ipv4
                    .iter()
                    .map(|n| IpAddr::V4(n.addr()))
                    .chain(i.ipv6.iter().map(|n| IpAddr::V6(n.addr())))
                    .collect();
                if addrs.is_empty() {
                    return Err(DeployError::Config {
                        field: "network",
                        reason: format!("interface `{name}` has no IP address"),
                    });
                }
                Ok(Some(addrs))
            }
        }
    }
}

/// How to join the DDS domain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DdsConfig {
    /// DDS domain id (default 0 = the real robot; unitree_mujoco's default is 1). `0..=232`
    /// (the RTPS port mapping with rustdds' defaults leaves no valid ports above).
    pub domain_id: u16,
    /// Interfaces to use (default all).
    pub network: NetworkSelect,
    /// The writer's RELIABLE max blocking time (default 100 ms, CycloneDDS' default, note §1.4).
    pub max_blocking_time: Duration,
    /// Refresh [`DdsEndpoint::other_writers`] every this many polls (default 100, i.e. every
    /// 0.2 s at 500 Hz); at least 1.
    pub discovery_scan_polls: u32,
    /// Make the reader RELIABLE instead of BEST_EFFORT (default false, as the SDKs' readers).
    /// A reliable reader acknowledges what it receives, so the writer on the other side can know
    /// its samples were delivered ([`DdsEndpoint::delivery_now`]); it matches reliable writers
    /// only (the SDKs' writers and ours are reliable).
    pub reliable_reader: bool,
}

impl Default for DdsConfig {
    fn default() -> Self {
        Self {
            domain_id: 0,
            network: NetworkSelect::All,
            max_blocking_time: Duration::from_millis(100),
            discovery_scan_polls: 100,
            reliable_reader: false,
        }
    }
}

impl DdsConfig {
    /// A config on `domain_id` using only the loopback interface (127.0.0.1); for same-host
    /// simulation and tests.
    pub fn loopback(domain_id: u16) -> Self {
        Self {
            domain_id,
            network: NetworkSelect::Addresses(vec![IpAddr::from([127, 0, 0, 1])]),
            ..Self::default()
        }
    }

    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), DeployError> {
        if self.domain_id > 232 {
            return Err(DeployError::Config {
                field: "domain_id",
                reason: format!("must be ≤ 232, got {}", self.domain_id),
            });
        }
        if self.discovery_scan_polls == 0 {
            return Err(DeployError::Config {
                field: "discovery_scan_polls",
                reason: "must be ≥ 1".into(),
            });
        }
        Ok(())
    }

    /// Writer QoS: RELIABLE, KEEP_LAST 1, VOLATILE.
    pub fn writer_qos(&self) -> QosPolicies {
        QosPolicyBuilder::new()
            .reliability(Reliability::Reliable {
                max_blocking_time: self.max_blocking_time.into(),
            })
            .history(History::KeepLast { depth: 1 })
            .durability(Durability::Volatile)
            .build()
    }

    /// Reader QoS: BEST_EFFORT (RELIABLE with [`DdsConfig::reliable_reader`]), KEEP_LAST 1,
    /// VOLATILE.
    pub fn reader_qos(&self) -> QosPolicies {
        let reliability = if self.reliable_reader {
            Reliability::Reliable {
                max_blocking_time: self.max_blocking_time.into(),
            }
        } else {
            Reliability::BestEffort
        };
        QosPolicyBuilder::new()
            .reliability(reliability)
            .history(History::KeepLast { depth: 1 })
            .durability(Durability::Volatile)
            .build()
    }
}

/// The rustdds (de)serializer adapter for the `unitree_hg` types: this crate's hand-written CDR
/// payload, CDR_LE out, CDR_LE or CDR_BE in.
pub struct HgCdrAdapter<D>(PhantomData<D>);

/// The decoder object of [`HgCdrAdapter`] (zero-sized).
pub struct HgCdrDecoder<D>(PhantomData<D>);

impl<D> Clone for HgCdrDecoder<D> {
    fn clone(&self) -> Self {
        Self(PhantomData)
    }
}

impl<D: Encode> SerializerAdapter<D> for HgCdrAdapter<D> {
    type Error = DeployError;
    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &D) -> Result<rustdds::bytes::Bytes, DeployError> {
        let mut v = vec![0u8; D::CDR_PAYLOAD_SIZE];
        cdr::write_cdr_payload(value, &mut v)?;
        Ok(rustdds::bytes::Bytes::from(v))
    }
}

const HG_ENCODINGS: [RepresentationIdentifier; 2] = [
    RepresentationIdentifier::CDR_LE,
    RepresentationIdentifier::CDR_BE,
];

impl<D: Encode> DeserializerAdapter<D> for HgCdrAdapter<D> {
    type Error = DeployError;
    type Decoded = D;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &HG_ENCODINGS
    }
    fn transform_decoded(decoded: D) -> D {
        decoded
    }
}

impl<'de, D: Encode> Decode<'de, D> for HgCdrDecoder<D> {
    type Error = DeployError;
    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<D, DeployError> {
        let little_endian = match encoding {
            RepresentationIdentifier::CDR_LE => true,
            RepresentationIdentifier::CDR_BE => false,
            other => {
                return Err(DeployError::CdrEncapsulation {
                    type_name: D::TYPE_NAME,
                    found: other.to_bytes(),
                });
            }
        };
        cdr::from_cdr_payload(input_bytes, little_endian)
    }
}

impl<D: Encode> DefaultDecoder<D> for HgCdrAdapter<D> {
    type Decoder = HgCdrDecoder<D>;
    const DECODER: Self::Decoder = HgCdrDecoder(PhantomData);
}

/// Most samples [`DdsEndpoint::poll`] takes in one call.
const MAX_TAKES_PER_POLL: usize = 16;

fn dds_err(op: &'static str) -> impl FnOnce(String) -> DeployError {
    move |message| DeployError::Dds { op, message }
}

/// One DDS participant with a writer of `Out` on one topic and a reader of `In` on another.
///
/// * Controller side: [`DdsTransport`] = `DdsEndpoint<LowCmd, LowState>` (writes `rt/lowcmd`,
///   reads `rt/lowstate`), a [`Transport`].
/// * Robot / simulator side: [`RobotSideTransport`] = `DdsEndpoint<LowState, LowCmd>` (writes
///   `rt/lowstate`, reads `rt/lowcmd`), a [`RobotTransport`].
///
/// rustdds runs its own event-loop thread per participant; this handle is polled from one thread.
pub struct DdsEndpoint<Out: Encode + 'static, In: Encode + 'static> {
    // Field order = drop order: endpoints before the participant.
    writer: DataWriter<Out, HgCdrAdapter<Out>>,
    reader: DataReader<In, HgCdrAdapter<In>>,
    participant: DomainParticipant,
    out_topic: &'static str,
    in_topic: &'static str,
    scan_every: u32,
    polls_since_scan: u32,
    other_writers: usize,
    published: u64,
    received: u64,
    decode_errors: u64,
}

/// The controller's link: writes `rt/lowcmd`, reads `rt/lowstate`.
pub type DdsTransport = DdsEndpoint<LowCmd, LowState>;
/// The robot's (or the sim bridge's) link: writes `rt/lowstate`, reads `rt/lowcmd`.
pub type RobotSideTransport = DdsEndpoint<LowState, LowCmd>;

impl DdsTransport {
    /// The controller endpoint: writer on `rt/lowcmd`, reader on `rt/lowstate`.
    pub fn controller(cfg: &DdsConfig) -> Result<Self, DeployError> {
        Self::new(cfg, TOPIC_LOWCMD, TOPIC_LOWSTATE)
    }
}

impl RobotSideTransport {
    /// The robot endpoint: writer on `rt/lowstate`, reader on `rt/lowcmd`.
    pub fn robot(cfg: &DdsConfig) -> Result<Self, DeployError> {
        Self::new(cfg, TOPIC_LOWSTATE, TOPIC_LOWCMD)
    }
}

impl<Out: Encode + 'static, In: Encode + 'static> DdsEndpoint<Out, In> {
    /// Joins the domain and creates the writer (on `out_topic`, type [`Encode::TYPE_NAME`] of
    /// `Out`) and the reader (on `in_topic`). Both topics key-less.
    pub fn new(
        cfg: &DdsConfig,
        out_topic: &'static str,
        in_topic: &'static str,
    ) -> Result<Self, DeployError> {
        cfg.validate()?;
        let mut b = DomainParticipantBuilder::new(cfg.domain_id);
        if let Some(addrs) = cfg.network.resolve()? {
            b = b.with_only_networks(addrs);
        }
        let participant = b
            .build()
            .map_err(|e| dds_err("create participant")(format!("{e:?}")))?;
        let wq = cfg.writer_qos();
        let rq = cfg.reader_qos();
        let t_out = participant
            .create_topic(
                out_topic.to_string(),
                Out::TYPE_NAME.to_string(),
                &wq,
                TopicKind::NoKey,
            )
            .map_err(|e| dds_err("create topic")(format!("{out_topic}: {e:?}")))?;
        let t_in = participant
            .create_topic(
                in_topic.to_string(),
                In::TYPE_NAME.to_string(),
                &rq,
                TopicKind::NoKey,
            )
            .map_err(|e| dds_err("create topic")(format!("{in_topic}: {e:?}")))?;
        let publisher = participant
            .create_publisher(&wq)
            .map_err(|e| dds_err("create publisher")(format!("{e:?}")))?;
        let subscriber = participant
            .create_subscriber(&rq)
            .map_err(|e| dds_err("create subscriber")(format!("{e:?}")))?;
        let writer = publisher
            .create_datawriter_no_key::<Out, HgCdrAdapter<Out>>(&t_out, Some(wq))
            .map_err(|e| dds_err("create writer")(format!("{out_topic}: {e:?}")))?;
        let reader = subscriber
            .create_datareader_no_key::<In, HgCdrAdapter<In>>(&t_in, Some(rq))
            .map_err(|e| dds_err("create reader")(format!("{in_topic}: {e:?}")))?;
        Ok(Self {
            writer,
            reader,
            participant,
            out_topic,
            in_topic,
            scan_every: cfg.discovery_scan_polls,
            polls_since_scan: 0,
            other_writers: 0,
            published: 0,
            received: 0,
            decode_errors: 0,
        })
    }

    /// Publishes one sample on the outgoing topic (sent as given: set the CRC first).
    pub fn write(&mut self, v: &Out) -> Result<(), DeployError>
    where
        Out: Copy,
    {
        self.writer
            .write(*v, None)
            .map_err(|e| dds_err("write")(format!("{}: {e}", self.out_topic)))?;
        self.published += 1;
        Ok(())
    }

    /// Takes every sample received since the last call and writes the newest into `out`; `true`
    /// if there was one. A sample that fails to decode is counted ([`DdsEndpoint::decode_errors`])
    /// and skipped. Every [`DdsConfig::discovery_scan_polls`] calls it also refreshes
    /// [`DdsEndpoint::other_writers`].
    pub fn poll(&mut self, out: &mut In) -> Result<bool, DeployError> {
        self.polls_since_scan += 1;
        if self.polls_since_scan >= self.scan_every {
            self.refresh_discovery();
        }
        let mut fresh = false;
        // KEEP_LAST 1 leaves at most a sample or two; the bound only guards against a reader
        // that keeps failing.
        for _ in 0..MAX_TAKES_PER_POLL {
            match self.reader.take_next_sample() {
                Ok(Some(s)) => {
                    *out = s.into_value();
                    self.received += 1;
                    fresh = true;
                }
                Ok(None) => break,
                // A payload our decoder rejected (wrong size or encoding); it is consumed.
                Err(_) => self.decode_errors += 1,
            }
        }
        Ok(fresh)
    }

    /// Re-reads the discovery database now (allocates); see [`DdsEndpoint::other_writers`].
    pub fn refresh_discovery(&mut self) {
        self.polls_since_scan = 0;
        let own = self.participant.guid().prefix;
        self.other_writers = self
            .participant
            .discovered_writers()
            .iter()
            .filter(|w| {
                w.publication_topic_data.topic_name == self.out_topic
                    && w.writer_proxy.remote_writer_guid.prefix != own
            })
            .count();
    }

    /// Writers on the outgoing topic other than this participant's, as of the last scan.
    pub fn other_writers(&self) -> usize {
        self.other_writers
    }

    /// Remote writers on the incoming topic known to discovery right now (allocates; for
    /// waiting on discovery before starting, not for the tick path).
    pub fn discovered_peer_writers(&self) -> usize {
        let own = self.participant.guid().prefix;
        self.participant
            .discovered_writers()
            .iter()
            .filter(|w| {
                w.publication_topic_data.topic_name == self.in_topic
                    && w.writer_proxy.remote_writer_guid.prefix != own
            })
            .count()
    }

    /// Remote readers on the outgoing topic known to discovery right now (allocates).
    pub fn discovered_peer_readers(&self) -> usize {
        let own = self.participant.guid().prefix;
        self.participant
            .discovered_readers()
            .iter()
            .filter(|r| {
                r.subscription_topic_data.topic_name() == self.out_topic
                    && r.reader_proxy.remote_reader_guid.prefix != own
            })
            .count()
    }

    /// What discovery and the writer's acknowledgement state say about the samples written so
    /// far (allocates: it lists the discovery database).
    ///
    /// * `readers`: remote readers of the outgoing topic with its type name, as discovery knows
    ///   them; `reliable`: those that announced RELIABLE (only those send ACKNACKs).
    /// * `acknowledged`: rustdds' `wait_for_acknowledgments` with zero wait, i.e. every reliable
    ///   reader the writer has matched acknowledged every sample up to the last one written. It
    ///   is also true while the writer has matched no reliable reader, which is why
    ///   [`Delivery::confirmed`] asks for `reliable == readers` as well.
    pub fn delivery_now(&self) -> Delivery {
        self.delivery_within(Duration::ZERO)
    }

    /// [`Self::delivery_now`], but waiting up to `max_wait` for the acknowledgements of every
    /// sample written so far (rustdds' `wait_for_acknowledgments(max_wait)`; it returns as soon
    /// as they are in). Waits only where waiting can help: when every known reader is reliable.
    pub fn delivery_within(&self, max_wait: Duration) -> Delivery {
        let own = self.participant.guid().prefix;
        let (mut readers, mut reliable) = (0, 0);
        for r in self.participant.discovered_readers() {
            let t = &r.subscription_topic_data;
            if t.topic_name() != self.out_topic
                || t.type_name() != Out::TYPE_NAME
                || r.reader_proxy.remote_reader_guid.prefix == own
            {
                continue;
            }
            readers += 1;
            if matches!(t.qos().reliability(), Some(Reliability::Reliable { .. })) {
                reliable += 1;
            }
        }
        let wait = if readers > 0 && reliable == readers {
            max_wait
        } else {
            Duration::ZERO
        };
        let acknowledged = self.writer.wait_for_acknowledgments(wait).unwrap_or(false);
        Delivery {
            readers,
            reliable,
            acknowledged,
        }
    }

    /// DDS domain id.
    pub fn domain_id(&self) -> u16 {
        self.participant.domain_id()
    }
    /// Samples published so far.
    pub fn published(&self) -> u64 {
        self.published
    }
    /// Samples received so far (each one taken, including those superseded within one poll).
    pub fn received(&self) -> u64 {
        self.received
    }
    /// Received samples that failed to decode.
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors
    }
}

impl Transport for DdsTransport {
    fn publish(&mut self, cmd: &LowCmd) -> Result<(), DeployError> {
        self.write(cmd)
    }
    fn poll_state(&mut self, out: &mut LowState) -> Result<bool, DeployError> {
        self.poll(out)
    }
    fn other_publishers(&self) -> usize {
        self.other_writers()
    }
    fn delivery(&mut self, max_wait: Duration) -> Delivery {
        self.delivery_within(max_wait)
    }
}

impl RobotTransport for RobotSideTransport {
    fn publish_state(&mut self, state: &LowState) -> Result<(), DeployError> {
        self.write(state)
    }
    fn poll_cmd(&mut self, out: &mut LowCmd) -> Result<bool, DeployError> {
        self.poll(out)
    }
}
