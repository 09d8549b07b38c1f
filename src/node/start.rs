//! Starting a node: registering with the ROS master without rosrust's panic. A master that does
//! not answer is one line naming its URI and a non-zero exit.

/// The master this node registers with: `__master:=` on the command line, else `ROS_MASTER_URI`
/// (rosrust's own rule).
pub fn master_uri() -> String {
    rosrust::api::resolve::master()
}

/// The one line of an init failure.
pub fn init_error(name: &str, uri: &str, err: &rosrust::error::Error) -> String {
    use rosrust::error::ErrorKind;
    match err.kind() {
        ErrorKind::Response(rosrust::error::ResponseError::Client(_)) | ErrorKind::Io(_) => format!(
            "{name}: the ROS master at {uri} did not answer (start roscore, or set ROS_MASTER_URI); not started"
        ),
        _ => {
            let text = err.to_string();
            let first = text.lines().next().unwrap_or_default();
            format!("{name}: cannot register with the ROS master at {uri}: {first}; not started")
        }
    }
}

/// `rosrust::try_init_with_options(name, capture_sigint)` and the logger services
/// ([`super::loggers`]), or the line of [`init_error`] on stderr and exit `code` (non-zero).
pub fn init_or_exit(name: &str, capture_sigint: bool, code: i32) {
    if let Err(e) = rosrust::try_init_with_options(name, capture_sigint) {
        eprintln!("{}", init_error(name, &master_uri(), &e));
        std::process::exit(code);
    }
    if let Err(e) = super::loggers::advertise() {
        eprintln!("{name}: {e}; not started");
        std::process::exit(code);
    }
}
