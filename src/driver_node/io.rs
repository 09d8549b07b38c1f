//! The I/O relay (motoman_driver's io_relay): `read_single_io` and `write_single_io` over their
//! own connection to the I/O port (50242), made on first use and again after a failure.

use std::sync::{Arc, Mutex};

use motomini_dik::motoros::driver::link::MotionLink;
use motomini_dik::motoros::wire::simple_message::{io_result, Body, Message, ReadSingleIo, WriteSingleIo};
use rosrust_msg::motoman_msgs::{ReadSingleIO, ReadSingleIORes, WriteSingleIO, WriteSingleIORes};

use super::IoConnector;
use crate::node::cannot_create;

/// The I/O relay's connector and its connection while open.
type IoSlot = Mutex<(IoConnector, Option<Box<dyn MotionLink>>)>;

/// The `read_single_io` and `write_single_io` services; `peer` is the I/O port's `host:port`.
pub(super) fn services(io: IoConnector, peer: String) -> Result<Vec<rosrust::Service>, String> {
    let io: Arc<IoSlot> = Arc::new(Mutex::new((io, None)));
    Ok(vec![read_service(io.clone(), peer.clone())?, write_service(io, peer)?])
}

fn read_service(io: Arc<IoSlot>, peer: String) -> Result<rosrust::Service, String> {
    rosrust::service::<ReadSingleIO, _>("read_single_io", move |req| {
        let reply = io_call(&io, &peer, Body::ReadSingleIo(ReadSingleIo { address: req.address }));
        Ok(match reply {
            Ok(Body::ReadSingleIoReply(r)) if r.result_code == io_result::OK => {
                ReadSingleIORes { message: String::new(), success: true, value: r.value as i32 }
            }
            Ok(Body::ReadSingleIoReply(r)) => ReadSingleIORes {
                message: format!(
                    "read_single_io {}: {} ({})",
                    req.address,
                    io_result::describe(r.result_code),
                    r.result_code
                ),
                success: false,
                value: 0,
            },
            Ok(other) => ReadSingleIORes { message: io_unexpected(&other), success: false, value: 0 },
            Err(m) => ReadSingleIORes { message: m, success: false, value: 0 },
        })
    })
    .map_err(|x| cannot_create("read_single_io service", x))
}

fn write_service(io: Arc<IoSlot>, peer: String) -> Result<rosrust::Service, String> {
    rosrust::service::<WriteSingleIO, _>("write_single_io", move |req| {
        let value = u32::try_from(req.value).unwrap_or(u32::MAX);
        let reply = io_call(&io, &peer, Body::WriteSingleIo(WriteSingleIo { address: req.address, value }));
        Ok(match reply {
            Ok(Body::WriteSingleIoReply(r)) if r.result_code == io_result::OK => {
                WriteSingleIORes { message: String::new(), success: true }
            }
            Ok(Body::WriteSingleIoReply(r)) => WriteSingleIORes {
                message: format!(
                    "write_single_io {} = {}: {} ({})",
                    req.address,
                    req.value,
                    io_result::describe(r.result_code),
                    r.result_code
                ),
                success: false,
            },
            Ok(other) => WriteSingleIORes { message: io_unexpected(&other), success: false },
            Err(m) => WriteSingleIORes { message: m, success: false },
        })
    })
    .map_err(|x| cannot_create("write_single_io service", x))
}

fn io_unexpected(body: &Body) -> String {
    match body {
        Body::MotionReply(r) => format!("the controller refused the I/O request: {}", r.describe()),
        other => format!("the controller answered the I/O request with message type {}", other.msg_type()),
    }
}

/// One I/O request/reply, connecting first if needed; a failed link is dropped (the next call
/// connects again).
fn io_call(io: &IoSlot, peer: &str, body: Body) -> Result<Body, String> {
    let mut guard = io.lock().unwrap_or_else(|p| p.into_inner());
    let (connect, link) = &mut *guard;
    if link.is_none() {
        *link = Some(connect().map_err(|e| format!("I/O: {e}"))?);
    }
    let l = link.as_mut().expect("just set");
    match l.exchange(&Message::request(body)) {
        Ok(m) => Ok(m.body),
        Err(err) => {
            *link = None;
            Err(format!("I/O request to {peer} failed: {err}"))
        }
    }
}
