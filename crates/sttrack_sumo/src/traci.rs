//! A small TraCI client (the TCP protocol of SUMO's Traffic Control Interface).
//!
//! A message is a 4-byte big-endian length (including itself) followed by commands; a command
//! is a length byte (or 0 and a 4-byte length when longer than 255 bytes), a command id and its
//! content. SUMO answers every command with a status (`0x00` OK, `0x01` not implemented,
//! `0xFF` error, plus a description) followed by its result, if any. Strings are a 4-byte
//! length and the bytes; doubles and integers are big-endian. Several commands go into one
//! message: each step sends every `moveToXY`, the new subscriptions and the simulation step
//! together, one round trip per step. Only loopback addresses are accepted.

use std::io::{Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpStream};
use std::time::{Duration, Instant};
use thiserror::Error;

/// TraCI command and variable ids used here (SUMO's `traci/constants.py`).
pub mod ids {
    /// Get the API version.
    pub const CMD_GETVERSION: u8 = 0x00;
    /// Advance the simulation.
    pub const CMD_SIMSTEP: u8 = 0x02;
    /// Close the connection and end SUMO.
    pub const CMD_CLOSE: u8 = 0x7f;
    /// Set a vehicle variable.
    pub const CMD_SET_VEHICLE_VARIABLE: u8 = 0xc4;
    /// Subscribe to vehicle variables.
    pub const CMD_SUBSCRIBE_VEHICLE_VARIABLE: u8 = 0xd4;
    /// Response of a vehicle subscription.
    pub const RESPONSE_SUBSCRIBE_VEHICLE_VARIABLE: u8 = 0xe4;
    /// Subscribe to simulation variables.
    pub const CMD_SUBSCRIBE_SIM_VARIABLE: u8 = 0xdb;
    /// Response of a simulation subscription.
    pub const RESPONSE_SUBSCRIBE_SIM_VARIABLE: u8 = 0xeb;
    /// Vehicles that departed in the last step (string list).
    pub const VAR_DEPARTED_VEHICLES_IDS: u8 = 0x74;
    /// Vehicles that arrived in the last step (string list).
    pub const VAR_ARRIVED_VEHICLES_IDS: u8 = 0x7a;
    /// Vehicles involved in a collision in the last step (string list).
    pub const VAR_COLLIDING_VEHICLES_IDS: u8 = 0x80;
    /// Speed, m/s.
    pub const VAR_SPEED: u8 = 0x40;
    /// Position of the front bumper, m (SUMO network frame).
    pub const VAR_POSITION: u8 = 0x42;
    /// Angle, degrees clockwise from north.
    pub const VAR_ANGLE: u8 = 0x43;
    /// Vehicle type id.
    pub const VAR_TYPE: u8 = 0x4f;
    /// Lane id.
    pub const VAR_LANE_ID: u8 = 0x51;
    /// Position along the lane, m.
    pub const VAR_LANEPOSITION: u8 = 0x56;
    /// Acceleration, m/s².
    pub const VAR_ACCELERATION: u8 = 0x72;
    /// Speed mode bit set (0: no safety checks).
    pub const VAR_SPEEDSETMODE: u8 = 0xb3;
    /// Lane-change mode bit set (0: no own lane changes).
    pub const VAR_LANECHANGE_MODE: u8 = 0xb6;
    /// Move a vehicle to x, y.
    pub const MOVE_TO_XY: u8 = 0xb4;
    /// Integer.
    pub const TYPE_INTEGER: u8 = 0x09;
    /// Double.
    pub const TYPE_DOUBLE: u8 = 0x0b;
    /// String.
    pub const TYPE_STRING: u8 = 0x0c;
    /// String list.
    pub const TYPE_STRINGLIST: u8 = 0x0e;
    /// Compound.
    pub const TYPE_COMPOUND: u8 = 0x0f;
    /// Signed byte.
    pub const TYPE_BYTE: u8 = 0x08;
    /// Unsigned byte.
    pub const TYPE_UBYTE: u8 = 0x07;
    /// 2-D position (two doubles).
    pub const POSITION_2D: u8 = 0x01;
    /// 3-D position (three doubles).
    pub const POSITION_3D: u8 = 0x03;
}
use ids::*;

/// A TraCI failure.
#[derive(Debug, Error)]
pub enum TraciError {
    /// The address is not a loopback address.
    #[error("TraCI: {0} is not a loopback address (only 127.0.0.1 is allowed)")]
    NotLoopback(SocketAddr),
    /// The connection could not be made or broke.
    #[error("TraCI connection to {addr}: {source}")]
    Io {
        /// Address.
        addr: SocketAddr,
        /// Cause.
        source: std::io::Error,
    },
    /// SUMO answered a command with an error status.
    #[error("TraCI command 0x{command:02x} failed: {message}")]
    Command {
        /// Command id.
        command: u8,
        /// SUMO's description.
        message: String,
    },
    /// The answer did not follow the protocol.
    #[error("TraCI protocol: {0}")]
    Protocol(String),
}

/// A value of a subscribed variable.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Double.
    Double(f64),
    /// Integer.
    Int(i32),
    /// String.
    Str(String),
    /// String list.
    List(Vec<String>),
    /// Position x, y (a 3-D position keeps x, y).
    Pos(f64, f64),
    /// Anything else (type id).
    Other(u8),
}

impl Value {
    /// The double, if it is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Double(v) => Some(*v),
            _ => None,
        }
    }
}

/// One subscription result: object id and its variables.
#[derive(Debug, Clone, PartialEq)]
pub struct SubscriptionResult {
    /// Response id (for example [`ids::RESPONSE_SUBSCRIBE_VEHICLE_VARIABLE`]).
    pub response: u8,
    /// Object id.
    pub object: String,
    /// (variable id, value).
    pub values: Vec<(u8, Value)>,
}

impl SubscriptionResult {
    /// The value of variable `var`.
    pub fn get(&self, var: u8) -> Option<&Value> {
        self.values.iter().find(|v| v.0 == var).map(|v| &v.1)
    }
}

/// Builder of one command's content.
#[derive(Debug, Default, Clone)]
pub struct Content(Vec<u8>);

impl Content {
    /// Appends an unsigned byte.
    pub fn u8(mut self, v: u8) -> Self {
        self.0.push(v);
        self
    }
    /// Appends a big-endian 32-bit integer.
    pub fn i32(mut self, v: i32) -> Self {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    /// Appends a big-endian double.
    pub fn f64(mut self, v: f64) -> Self {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    /// Appends a string (length and bytes).
    pub fn str(mut self, s: &str) -> Self {
        let n = i32::try_from(s.len()).unwrap_or(i32::MAX);
        self.0.extend_from_slice(&n.to_be_bytes());
        self.0.extend_from_slice(s.as_bytes());
        self
    }
}

/// What answer a queued command expects after its status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    Nothing,
    Version,
    Subscription,
    Step,
}

/// A TraCI connection.
pub struct Client {
    stream: TcpStream,
    addr: SocketAddr,
    out: Vec<u8>,
    queue: Vec<(u8, Expect)>,
}

/// The answers of one batch.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Answers {
    /// Subscription results returned by subscribe commands and the step.
    pub subscriptions: Vec<SubscriptionResult>,
    /// API version and SUMO's identification, when asked.
    pub version: Option<(i32, String)>,
}

impl Client {
    /// Connects to SUMO on `127.0.0.1:port`, retrying until `timeout`.
    pub fn connect(port: u16, timeout: Duration) -> Result<Self, TraciError> {
        Self::connect_addr(
            SocketAddr::from((Ipv4Addr::LOCALHOST, port)),
            timeout,
            || true,
        )
    }

    /// Connects to `addr` (must be loopback), retrying every 50 ms until `timeout` while
    /// `keep_trying` says so (for example while the SUMO process is alive).
    pub fn connect_addr(
        addr: SocketAddr,
        timeout: Duration,
        mut keep_trying: impl FnMut() -> bool,
    ) -> Result<Self, TraciError> {
        if !addr.ip().is_loopback() {
            return Err(TraciError::NotLoopback(addr));
        }
        let start = Instant::now();
        loop {
            match TcpStream::connect_timeout(&addr, Duration::from_millis(500)) {
                Ok(stream) => {
                    let _ = stream.set_nodelay(true);
                    return Ok(Self {
                        stream,
                        addr,
                        out: Vec::new(),
                        queue: Vec::new(),
                    });
                }
                Err(e) => {
                    if start.elapsed() >= timeout || !keep_trying() {
                        return Err(TraciError::Io { addr, source: e });
                    }
                    std::thread::sleep(Duration::from_millis(50));
                }
            }
        }
    }

    fn queue(&mut self, id: u8, content: &Content, expect: Expect) {
        let len = content.0.len() + 2;
        if len <= 255 {
            self.out.push(len as u8);
        } else {
            self.out.push(0);
            let n = i32::try_from(len + 4).unwrap_or(i32::MAX);
            self.out.extend_from_slice(&n.to_be_bytes());
        }
        self.out.push(id);
        self.out.extend_from_slice(&content.0);
        self.queue.push((id, expect));
    }

    /// Queues `getVersion`.
    pub fn get_version(&mut self) {
        self.queue(CMD_GETVERSION, &Content::default(), Expect::Version);
    }

    /// Queues one simulation step (to the next step of SUMO's `--step-length`).
    pub fn simulation_step(&mut self) {
        self.queue(CMD_SIMSTEP, &Content::default().f64(0.0), Expect::Step);
    }

    /// Queues a subscription to simulation variables.
    pub fn subscribe_simulation(&mut self, vars: &[u8]) {
        self.subscribe(CMD_SUBSCRIBE_SIM_VARIABLE, "", vars);
    }

    /// Queues a subscription to variables of vehicle `id` (for the rest of the run).
    pub fn subscribe_vehicle(&mut self, id: &str, vars: &[u8]) {
        self.subscribe(CMD_SUBSCRIBE_VEHICLE_VARIABLE, id, vars);
    }

    fn subscribe(&mut self, cmd: u8, id: &str, vars: &[u8]) {
        let mut c = Content::default()
            .f64(-1_073_741_824.0)
            .f64(1_073_741_824.0)
            .str(id)
            .u8(u8::try_from(vars.len()).unwrap_or(u8::MAX));
        for &v in vars {
            c = c.u8(v);
        }
        self.queue(cmd, &c, Expect::Subscription);
    }

    /// Queues setting an integer vehicle variable (speed mode, lane-change mode).
    pub fn set_vehicle_int(&mut self, id: &str, var: u8, value: i32) {
        let c = Content::default()
            .u8(var)
            .str(id)
            .u8(TYPE_INTEGER)
            .i32(value);
        self.queue(CMD_SET_VEHICLE_VARIABLE, &c, Expect::Nothing);
    }

    /// Queues setting a double vehicle variable.
    pub fn set_vehicle_double(&mut self, id: &str, var: u8, value: f64) {
        let c = Content::default()
            .u8(var)
            .str(id)
            .u8(TYPE_DOUBLE)
            .f64(value);
        self.queue(CMD_SET_VEHICLE_VARIABLE, &c, Expect::Nothing);
    }

    /// Queues `vehicle.moveToXY(id, edge, lane, x, y, angle_deg, keep_route)`: the front
    /// bumper to `x, y` (SUMO frame), heading `angle_deg` clockwise from north.
    #[allow(clippy::too_many_arguments)]
    pub fn move_to_xy(
        &mut self,
        id: &str,
        edge: &str,
        lane: i32,
        x: f64,
        y: f64,
        angle_deg: f64,
        keep_route: i8,
    ) {
        let c = Content::default()
            .u8(MOVE_TO_XY)
            .str(id)
            .u8(TYPE_COMPOUND)
            .i32(6)
            .u8(TYPE_STRING)
            .str(edge)
            .u8(TYPE_INTEGER)
            .i32(lane)
            .u8(TYPE_DOUBLE)
            .f64(x)
            .u8(TYPE_DOUBLE)
            .f64(y)
            .u8(TYPE_DOUBLE)
            .f64(angle_deg)
            .u8(TYPE_BYTE)
            .u8(keep_route.to_be_bytes()[0]);
        self.queue(CMD_SET_VEHICLE_VARIABLE, &c, Expect::Nothing);
    }

    /// Queues `close` (SUMO ends).
    pub fn close(&mut self) {
        self.queue(CMD_CLOSE, &Content::default(), Expect::Nothing);
    }

    /// Sends the queued commands as one message and reads their answers.
    pub fn send(&mut self) -> Result<Answers, TraciError> {
        let io = |addr| move |source| TraciError::Io { addr, source };
        let total = u32::try_from(self.out.len() + 4)
            .map_err(|_| TraciError::Protocol("message too long".into()))?;
        let mut msg = Vec::with_capacity(self.out.len() + 4);
        msg.extend_from_slice(&total.to_be_bytes());
        msg.append(&mut self.out);
        let queue = std::mem::take(&mut self.queue);
        self.stream.write_all(&msg).map_err(io(self.addr))?;
        let mut head = [0u8; 4];
        self.stream.read_exact(&mut head).map_err(io(self.addr))?;
        let n = u32::from_be_bytes(head) as usize;
        if n < 4 {
            return Err(TraciError::Protocol(format!("message length {n}")));
        }
        let mut body = vec![0u8; n - 4];
        self.stream.read_exact(&mut body).map_err(io(self.addr))?;
        parse_answers(&body, &queue)
    }
}

/// A reader over an answer.
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], TraciError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| {
                TraciError::Protocol(format!("answer ends at byte {}", self.buf.len()))
            })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, TraciError> {
        Ok(self.take(1)?[0])
    }
    fn i32(&mut self) -> Result<i32, TraciError> {
        let b = self.take(4)?;
        Ok(i32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn f64(&mut self) -> Result<f64, TraciError> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_be_bytes(a))
    }
    fn count(&mut self) -> Result<usize, TraciError> {
        let n = self.i32()?;
        usize::try_from(n).map_err(|_| TraciError::Protocol(format!("negative count {n}")))
    }
    fn string(&mut self) -> Result<String, TraciError> {
        let n = self.count()?;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
    /// Command header: returns (command id, end position).
    fn command(&mut self) -> Result<(u8, usize), TraciError> {
        let start = self.pos;
        let l = self.u8()?;
        let len = if l == 0 {
            self.count()?
        } else {
            usize::from(l)
        };
        let id = self.u8()?;
        Ok((id, start + len))
    }
    fn value(&mut self) -> Result<Value, TraciError> {
        let ty = self.u8()?;
        Ok(match ty {
            TYPE_DOUBLE => Value::Double(self.f64()?),
            TYPE_INTEGER => Value::Int(self.i32()?),
            TYPE_STRING => Value::Str(self.string()?),
            TYPE_STRINGLIST => {
                let n = self.count()?;
                let mut v = Vec::with_capacity(n.min(4096));
                for _ in 0..n {
                    v.push(self.string()?);
                }
                Value::List(v)
            }
            POSITION_2D => Value::Pos(self.f64()?, self.f64()?),
            POSITION_3D => {
                let (x, y) = (self.f64()?, self.f64()?);
                self.f64()?;
                Value::Pos(x, y)
            }
            TYPE_UBYTE | TYPE_BYTE => Value::Int(i32::from(self.u8()?)),
            other => {
                return Err(TraciError::Protocol(format!(
                    "unsupported value type 0x{other:02x}"
                )));
            }
        })
    }
    fn subscription(&mut self) -> Result<SubscriptionResult, TraciError> {
        let (response, end) = self.command()?;
        let object = self.string()?;
        let n = self.u8()?;
        let mut values = Vec::with_capacity(usize::from(n));
        for _ in 0..n {
            let var = self.u8()?;
            let status = self.u8()?;
            let v = self.value()?;
            if status != 0 {
                let msg = match v {
                    Value::Str(s) => s,
                    _ => String::new(),
                };
                return Err(TraciError::Command {
                    command: response,
                    message: format!("variable 0x{var:02x} of `{object}`: {msg}"),
                });
            }
            values.push((var, v));
        }
        self.pos = self.pos.max(end);
        Ok(SubscriptionResult {
            response,
            object,
            values,
        })
    }
}

fn parse_answers(body: &[u8], queue: &[(u8, Expect)]) -> Result<Answers, TraciError> {
    let mut r = Reader { buf: body, pos: 0 };
    let mut out = Answers::default();
    for &(cmd, expect) in queue {
        let (id, end) = r.command()?;
        let status = r.u8()?;
        let message = r.string()?;
        r.pos = r.pos.max(end);
        if id != cmd {
            return Err(TraciError::Protocol(format!(
                "answer for command 0x{id:02x}, expected 0x{cmd:02x}"
            )));
        }
        if status != 0 {
            return Err(TraciError::Command {
                command: cmd,
                message,
            });
        }
        match expect {
            Expect::Nothing => {}
            Expect::Version => {
                let (_, end) = r.command()?;
                let api = r.i32()?;
                let name = r.string()?;
                r.pos = r.pos.max(end);
                out.version = Some((api, name));
            }
            Expect::Subscription => out.subscriptions.push(r.subscription()?),
            Expect::Step => {
                let n = r.count()?;
                for _ in 0..n {
                    out.subscriptions.push(r.subscription()?);
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_of_a_batch_parse() {
        // status OK for a set command, then a step with one vehicle subscription
        let mut b = vec![7u8, CMD_SET_VEHICLE_VARIABLE, 0, 0, 0, 0, 0];
        b.extend_from_slice(&[7, CMD_SIMSTEP, 0, 0, 0, 0, 0]);
        b.extend_from_slice(&1i32.to_be_bytes());
        let mut sub = vec![RESPONSE_SUBSCRIBE_VEHICLE_VARIABLE];
        sub.extend_from_slice(&1i32.to_be_bytes());
        sub.push(b'v');
        sub.push(2);
        sub.extend_from_slice(&[VAR_SPEED, 0, TYPE_DOUBLE]);
        sub.extend_from_slice(&12.5f64.to_be_bytes());
        sub.extend_from_slice(&[VAR_POSITION, 0, POSITION_2D]);
        sub.extend_from_slice(&1.0f64.to_be_bytes());
        sub.extend_from_slice(&(-2.0f64).to_be_bytes());
        b.push(u8::try_from(sub.len() + 1).unwrap());
        b.extend_from_slice(&sub);
        let a = parse_answers(
            &b,
            &[
                (CMD_SET_VEHICLE_VARIABLE, Expect::Nothing),
                (CMD_SIMSTEP, Expect::Step),
            ],
        )
        .unwrap();
        assert_eq!(a.subscriptions.len(), 1);
        assert_eq!(a.subscriptions[0].object, "v");
        assert_eq!(
            a.subscriptions[0].get(VAR_SPEED),
            Some(&Value::Double(12.5))
        );
        assert_eq!(
            a.subscriptions[0].get(VAR_POSITION),
            Some(&Value::Pos(1.0, -2.0))
        );
    }

    #[test]
    fn error_status_is_the_command_error() {
        let mut b = vec![0u8, 0, 0, 0, 14, CMD_SET_VEHICLE_VARIABLE, 0xff];
        b.extend_from_slice(&3i32.to_be_bytes());
        b.extend_from_slice(b"bad");
        let e = parse_answers(&b, &[(CMD_SET_VEHICLE_VARIABLE, Expect::Nothing)]).unwrap_err();
        assert_eq!(e.to_string(), "TraCI command 0xc4 failed: bad");
    }

    #[test]
    fn non_loopback_is_refused() {
        let addr: SocketAddr = "192.0.2.1:8813".parse().unwrap();
        let e = Client::connect_addr(addr, Duration::from_millis(1), || false)
            .err()
            .unwrap();
        assert!(matches!(e, TraciError::NotLoopback(_)));
    }
}
