//! # neuromotor-ros2
//!
//! neuromotor on a real robot: ROS 2 over DDS with `ros2-client` and RustDDS (pure Rust, so
//! building and testing need no ROS installation; on a real network it talks to ROS 2 nodes on
//! the same domain). The messages as ROS 2 defines them ([`msgs`]); the DDS participant
//! restricted to the networks a user names, optionally under DDS Security ([`Transport`]); the
//! node's loop apart from DDS ([`control_loop`]: joint states by name from one pinned publisher,
//! a controller that is a parameter ([`controller`]), a reference ([`mod@reference`]), efforts
//! within the URDF's limits, a watchdog) and on DDS ([`node`]); a simulated robot behind the
//! same topics ([`sim`]); rosbag2 joint states for `fit` ([`bag`]); `SCHED_FIFO` and locked
//! memory for both, as ros2_control runs on a real arm ([`realtime`]).
//!
//! ```
//! use neuromotor_ros2::msgs::{JointState, Ros2Type};
//! assert_eq!(JointState::type_name().dds_msg_type(), "sensor_msgs::msg::dds_::JointState_");
//! ```
#![deny(missing_docs)]

pub mod bag;
pub mod control_loop;
pub mod controller;
pub mod joints;
pub mod msgs;
pub mod node;
pub mod realtime;
pub mod reference;
pub mod sim;

use std::net::IpAddr;

/// The largest DDS domain: its ports must stay below 65536 (ROS 2 advises 0–101 and 215–232).
pub const MAX_DOMAIN: u16 = 232;

/// Where the node's DDS participant lives: its domain and the networks it may use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Transport {
    /// The DDS domain (ROS 2's `ROS_DOMAIN_ID`).
    pub domain: u16,
    /// The interfaces' addresses it binds to and announces; empty: every interface, as ROS 2
    /// does.
    pub only: Vec<IpAddr>,
    /// DDS Security as SROS2 configures it: the enclave's folder of a keystore (its
    /// `identity_ca.cert.pem`, `cert.pem`, `key.pem`, `permissions_ca.cert.pem`,
    /// `governance.p7s`, `permissions.p7s`); `None`: plain DDS, where any process on the
    /// domain may publish.
    pub security: Option<std::path::PathBuf>,
}

impl Transport {
    /// Domain `domain` on loopback only (tests, one machine).
    pub fn loopback(domain: u16) -> Transport {
        Transport { domain, only: vec![IpAddr::V4(std::net::Ipv4Addr::LOCALHOST)], security: None }
    }

    /// The ros2-client context of this transport.
    ///
    /// # Errors
    /// The participant cannot be created (ports taken, no such interface), as RustDDS says.
    pub fn context(&self) -> Result<ros2_client::Context, Error> {
        if self.domain > MAX_DOMAIN {
            return Err(Error::Dds(format!(
                "domain {}: DDS's port mapping (7400 + 250 × domain + …) leaves 0–{MAX_DOMAIN}",
                self.domain
            )));
        }
        let mut b = rustdds::DomainParticipantBuilder::new(self.domain);
        if !self.only.is_empty() {
            b = b.with_only_networks(self.only.iter().copied());
        }
        if let Some(dir) = &self.security {
            b = secure(b, dir)?;
        }
        let p = b.build().map_err(|e| Error::Dds(format!("domain {}: {e:?}", self.domain)))?;
        ros2_client::Context::from_domain_participant(p)
            .map_err(|e| Error::Dds(format!("domain {}: {e:?}", self.domain)))
    }
}

/// The participant authenticated by the enclave at `dir` and held to its permissions
/// (RustDDS's built-in plugins: PKI-DH authentication, access control, AES-GCM).
#[cfg(feature = "security")]
fn secure(
    b: rustdds::DomainParticipantBuilder,
    dir: &std::path::Path,
) -> Result<rustdds::DomainParticipantBuilder, Error> {
    for f in SROS2_FILES {
        if !dir.join(f).is_file() {
            return Err(Error::Dds(format!(
                "the security enclave {} has no {f} (an SROS2 enclave holds {})",
                dir.display(),
                SROS2_FILES.join(", ")
            )));
        }
    }
    // SROS2's keys are not encrypted: no password.
    let files =
        rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new());
    Ok(b.builtin_security(files))
}

#[cfg(not(feature = "security"))]
fn secure(
    _: rustdds::DomainParticipantBuilder,
    dir: &std::path::Path,
) -> Result<rustdds::DomainParticipantBuilder, Error> {
    Err(Error::Dds(format!(
        "DDS Security (the enclave {}) needs a build with the `security` feature",
        dir.display()
    )))
}

/// The files of an SROS2 enclave.
pub const SROS2_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// DDS refused (the participant, a topic, a reader or writer).
    #[error("DDS: {0}")]
    Dds(String),
    /// The real-time set-up was refused ([`realtime::apply`]).
    #[error("real-time scheduling: {0}")]
    Realtime(String),
}
