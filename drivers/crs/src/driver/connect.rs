//! The connect sequence (docs/crs-protocol.md §10): probe with a CR; if no
//! prompt, the ACI → terminal handshake (either captured variant, never
//! fatal); sync on a prompt; `NOHELP`; `STATUS`; `SPEED`; a first `W2`
//! that checks the pulse table.

use super::CrsArm;
use crate::aci::{self, Variant};
use crate::arm::{ControllerInfo, Progress};
use crate::codec::Command;
use crate::error::ArmError;
use crate::fixtures::{ACI_ENQ_REPLY, ACI_EOT};
use crate::settings::AciMode;
use crate::state::State;
use crate::transport::Transport;

impl<T: Transport> CrsArm<T> {
    pub(super) fn connect_sequence(&mut self) -> Result<ControllerInfo, ArmError> {
        if !self.link.is_open() {
            return Err(ArmError::NotReady(State::Disconnected));
        }
        self.link.connecting = true;
        let r = self.connect_steps();
        self.link.connecting = false;
        r
    }

    fn connect_steps(&mut self) -> Result<ControllerInfo, ArmError> {
        self.position = None;
        self.link.echo = None;
        self.state = State::Probing;
        let via_aci = match self.probe() {
            Ok(true) => false,
            Ok(false) if self.settings.aci != AciMode::Off => {
                self.link.forget_owed();
                self.state = State::AciHandshake;
                self.aci_handshake().map_err(|e| self.gone(e))?;
                true
            }
            Ok(false) => false,
            Err(e) => return Err(self.gone(e)),
        };
        self.state = State::Syncing;
        let t = self.query_timeout(16);
        match self.link.exchange(&Command::Empty, t) {
            Ok(_) => {}
            Err(ArmError::Timeout { .. }) => return Err(self.gone(ArmError::NoPrompt)),
            Err(e) => return Err(self.gone(e)),
        }
        // Whatever preceded the first prompt (boot text, handshake bytes,
        // prompts answering earlier CRs) is stale.
        let quiet = self.settings.transfer_time(16) + std::time::Duration::from_millis(20);
        self.link.settle(quiet).map_err(|e| self.gone(e))?;
        let stale = self.link.take_unsolicited();
        if !stale.is_empty() {
            tracing::debug!(?stale, "discarded output from before the prompt");
        }
        self.state = State::Configuring;
        self.configure(via_aci).map_err(|e| self.halt_after(e))
    }

    fn gone(&mut self, e: ArmError) -> ArmError {
        self.link.close();
        self.state = State::Disconnected;
        e
    }

    /// A CR and a short wait for any prompt.
    fn probe(&mut self) -> Result<bool, ArmError> {
        match self
            .link
            .exchange(&Command::Empty, self.settings.probe_timeout)
        {
            Ok(_) => Ok(true),
            Err(ArmError::Timeout { .. }) => Ok(false),
            Err(e) => Err(e),
        }
    }

    fn aci_handshake(&mut self) -> Result<(), ArmError> {
        let variants: &[Variant] = match self.settings.aci {
            AciMode::Auto => &[Variant::S4, Variant::S5],
            AciMode::S4 => &[Variant::S4],
            AciMode::S5 => &[Variant::S5],
            AciMode::Off => &[],
        };
        for &v in variants {
            if self.try_aci(v)? {
                return Ok(());
            }
        }
        tracing::warn!("no answer to the ACI handshake; trying to sync anyway");
        Ok(())
    }

    /// One variant of the handshake; `false` when the controller did not
    /// answer the enquiry. Odd replies later on are logged, not fatal (S4
    /// ignores them too).
    fn try_aci(&mut self, v: Variant) -> Result<bool, ArmError> {
        let step = self.settings.handshake_step;
        self.link.write_raw(&v.enquiry())?;
        let r = self.link.read_raw(step, 3, |b| b.len() == 3)?;
        if r != ACI_ENQ_REPLY {
            tracing::debug!(?v, reply = ?r, "ACI enquiry not answered");
            return Ok(false);
        }
        self.link.write_raw(&v.header())?;
        let r = self
            .link
            .read_raw(step, 8, |b| b.len() >= 3 && b[2..].contains(&aci::ETX))?;
        if !aci::is_header_reply(&r) {
            tracing::warn!(?v, reply = ?r, "unexpected reply to the ACI header");
        }
        self.link.write_raw(&[aci::ACK])?;
        let r = self.link.read_raw(step, 1, |b| !b.is_empty())?;
        if r != [ACI_EOT] {
            tracing::warn!(?v, reply = ?r, "expected EOT in the ACI handshake");
        }
        self.link.write_raw(v.finish())?;
        // The controller greets terminal mode with a prompt (S5).
        if !self.link.await_prompt(step)? {
            tracing::warn!(?v, "no prompt after the ACI handshake");
        }
        Ok(true)
    }

    fn configure(&mut self, via_aci: bool) -> Result<ControllerInfo, ArmError> {
        let cfg = self.settings.config_timeout;
        self.link.exchange(&Command::Nohelp, cfg)?;
        let status = self.read_status()?;
        self.link
            .exchange(&Command::Speed(self.settings.speed), cfg)?;
        self.speed = self.settings.speed;
        let position = self.read_w2()?;
        self.check_unsolicited(&mut |_: Progress| {})?;
        self.state = Self::state_from(&status);
        tracing::debug!(
            version = %status.version,
            robot = %status.robot,
            state = ?self.state,
            "connected"
        );
        Ok(ControllerInfo {
            echo: self.link.echo.unwrap_or(false),
            status,
            position,
            via_aci,
            state: self.state,
        })
    }
}
