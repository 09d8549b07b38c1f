//! The I/O relay (motoman_driver's io_relay): `read_single_io`, `write_single_io`,
//! `read_group_io`, `write_group_io`, `read_mregister` and `write_mregister` over their own
//! connection to the I/O port (50242), made on first use and again after a failure. The
//! controller decides what it accepts (the YRC1000micro's ranges, the 8/9 rule, the value
//! bounds: `motomini_dik::motoros::wire::io_rules`); a refusal is answered `success: false`
//! with a message naming the service, the address (and value) and MotoROS' result code.

use std::sync::{Arc, Mutex};

use motomini_dik::motoros::driver::link::MotionLink;
use motomini_dik::motoros::wire::simple_message::{
    io_result, Body, Message, ReadGroupIo, ReadMRegister, ReadSingleIo, WriteGroupIo, WriteMRegister, WriteSingleIo,
};
use rosrust_msg::motoman_msgs::{
    ReadGroupIO, ReadGroupIORes, ReadMRegister as ReadMRegisterSrv, ReadMRegisterRes, ReadSingleIO, ReadSingleIORes,
    WriteGroupIO, WriteGroupIORes, WriteMRegister as WriteMRegisterSrv, WriteMRegisterRes, WriteSingleIO,
    WriteSingleIORes,
};

use super::IoConnector;
use crate::node::cannot_create;

/// The I/O relay's connector and its connection while open.
type IoSlot = Mutex<(IoConnector, Option<Box<dyn MotionLink>>)>;

/// The I/O port: its connection and its `host:port` for messages.
#[derive(Clone)]
struct IoPort {
    slot: Arc<IoSlot>,
    peer: Arc<str>,
}

/// The six I/O services; `peer` is the I/O port's `host:port`.
pub(super) fn services(io: IoConnector, peer: String) -> Result<Vec<rosrust::Service>, String> {
    let port = IoPort { slot: Arc::new(Mutex::new((io, None))), peer: peer.into() };
    Ok(vec![
        read_single_service(port.clone())?,
        write_single_service(port.clone())?,
        read_group_service(port.clone())?,
        write_group_service(port.clone())?,
        read_mregister_service(port.clone())?,
        write_mregister_service(port)?,
    ])
}

fn read_single_service(port: IoPort) -> Result<rosrust::Service, String> {
    const NAME: &str = "read_single_io";
    rosrust::service::<ReadSingleIO, _>(NAME, move |req| {
        let what = req.address.to_string();
        Ok(match port.request(NAME, &what, Body::ReadSingleIo(ReadSingleIo { address: req.address })) {
            Ok(value) => ReadSingleIORes { message: String::new(), success: true, value: value as i32 },
            Err(message) => ReadSingleIORes { message, success: false, value: 0 },
        })
    })
    .map_err(|x| cannot_create("read_single_io service", x))
}

fn write_single_service(port: IoPort) -> Result<rosrust::Service, String> {
    const NAME: &str = "write_single_io";
    rosrust::service::<WriteSingleIO, _>(NAME, move |req| {
        let what = format!("{} = {}", req.address, req.value);
        // A negative value reaches MotoROS' UINT32 as a large one: refused as invalid (1003).
        let body = Body::WriteSingleIo(WriteSingleIo { address: req.address, value: req.value as u32 });
        Ok(match port.request(NAME, &what, body) {
            Ok(_) => WriteSingleIORes { message: String::new(), success: true },
            Err(message) => WriteSingleIORes { message, success: false },
        })
    })
    .map_err(|x| cannot_create("write_single_io service", x))
}

fn read_group_service(port: IoPort) -> Result<rosrust::Service, String> {
    const NAME: &str = "read_group_io";
    rosrust::service::<ReadGroupIO, _>(NAME, move |req| {
        let what = req.address.to_string();
        Ok(match port.request(NAME, &what, Body::ReadGroupIo(ReadGroupIo { address: req.address })) {
            Ok(value) => match u8::try_from(value) {
                Ok(value) => ReadGroupIORes { message: String::new(), success: true, value },
                Err(_) => {
                    ReadGroupIORes { message: out_of_type(NAME, &what, value, "uint8"), success: false, value: 0 }
                }
            },
            Err(message) => ReadGroupIORes { message, success: false, value: 0 },
        })
    })
    .map_err(|x| cannot_create("read_group_io service", x))
}

fn write_group_service(port: IoPort) -> Result<rosrust::Service, String> {
    const NAME: &str = "write_group_io";
    rosrust::service::<WriteGroupIO, _>(NAME, move |req| {
        let what = format!("{} = {}", req.address, req.value);
        let body = Body::WriteGroupIo(WriteGroupIo { address: req.address, value: u32::from(req.value) });
        Ok(match port.request(NAME, &what, body) {
            Ok(_) => WriteGroupIORes { message: String::new(), success: true },
            Err(message) => WriteGroupIORes { message, success: false },
        })
    })
    .map_err(|x| cannot_create("write_group_io service", x))
}

fn read_mregister_service(port: IoPort) -> Result<rosrust::Service, String> {
    const NAME: &str = "read_mregister";
    rosrust::service::<ReadMRegisterSrv, _>(NAME, move |req| {
        let what = req.address.to_string();
        Ok(match port.request(NAME, &what, Body::ReadMRegister(ReadMRegister { address: req.address })) {
            Ok(value) => match u16::try_from(value) {
                Ok(value) => ReadMRegisterRes { message: String::new(), success: true, value },
                Err(_) => {
                    ReadMRegisterRes { message: out_of_type(NAME, &what, value, "uint16"), success: false, value: 0 }
                }
            },
            Err(message) => ReadMRegisterRes { message, success: false, value: 0 },
        })
    })
    .map_err(|x| cannot_create("read_mregister service", x))
}

fn write_mregister_service(port: IoPort) -> Result<rosrust::Service, String> {
    const NAME: &str = "write_mregister";
    rosrust::service::<WriteMRegisterSrv, _>(NAME, move |req| {
        let what = format!("{} = {}", req.address, req.value);
        let body = Body::WriteMRegister(WriteMRegister { address: req.address, value: u32::from(req.value) });
        Ok(match port.request(NAME, &what, body) {
            Ok(_) => WriteMRegisterRes { message: String::new(), success: true },
            Err(message) => WriteMRegisterRes { message, success: false },
        })
    })
    .map_err(|x| cannot_create("write_mregister service", x))
}

/// A value the controller sent that the service's response type cannot hold.
fn out_of_type(service: &str, what: &str, value: u32, ty: &str) -> String {
    format!("{service} {what}: the controller answered value {value}, which does not fit the response's {ty}")
}

impl IoPort {
    /// One I/O request and its reply: Ok(the reply's value, 0 for a write) when the controller
    /// answered result 0; else the message, naming `service`, `what` (the address, and value),
    /// and the controller's result code, or what went wrong on the link.
    fn request(&self, service: &str, what: &str, body: Body) -> Result<u32, String> {
        let expected = reply_type(&body);
        let reply = io_call(&self.slot, &self.peer, body).map_err(|e| format!("{service} {what}: {e}"))?;
        match value_and_code(&reply) {
            Some((value, io_result::OK)) if reply.msg_type() == expected => Ok(value),
            Some((_, code)) if reply.msg_type() == expected => {
                let text = format!("{service} {what}: {} ({code})", io_result::describe(code));
                rosrust::ros_err!("{}", text);
                Err(text)
            }
            _ => {
                let text = format!("{service} {what}: {}", io_unexpected(&reply, expected));
                rosrust::ros_err!("{}", text);
                Err(text)
            }
        }
    }
}

/// The message type that answers an I/O request (the M registers' replies reuse the request's).
fn reply_type(request: &Body) -> i32 {
    use motomini_dik::motoros::wire::simple_message::msg_type;
    match request {
        Body::ReadSingleIo(_) => msg_type::READ_SINGLE_IO_REPLY,
        Body::WriteSingleIo(_) => msg_type::WRITE_SINGLE_IO_REPLY,
        Body::ReadGroupIo(_) => msg_type::READ_GROUP_IO_REPLY,
        Body::WriteGroupIo(_) => msg_type::WRITE_GROUP_IO_REPLY,
        other => other.msg_type(),
    }
}

/// (value, result code) of an I/O reply body (value 0 for a write's); None for any other body.
fn value_and_code(reply: &Body) -> Option<(u32, i32)> {
    match *reply {
        Body::ReadSingleIoReply(r) => Some((r.value, r.result_code)),
        Body::ReadGroupIoReply(r) => Some((r.value, r.result_code)),
        Body::ReadMRegisterReply(r) => Some((r.value, r.result_code)),
        Body::WriteSingleIoReply(r) => Some((0, r.result_code)),
        Body::WriteGroupIoReply(r) => Some((0, r.result_code)),
        Body::WriteMRegisterReply(r) => Some((0, r.result_code)),
        _ => None,
    }
}

fn io_unexpected(body: &Body, expected: i32) -> String {
    match body {
        Body::MotionReply(r) => format!("the controller refused the I/O request: {}", r.describe()),
        other => format!(
            "the controller answered the I/O request with message type {} (expected {expected})",
            other.msg_type()
        ),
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
