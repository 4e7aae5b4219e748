//! What running unattended needs around the app: listening with a message
//! that says what to do when the address is taken, stopping gracefully on
//! SIGTERM (what systemd, Docker and Kubernetes send) or Ctrl-C, and one log
//! line per request.

use std::io::Write as _;
use std::net::SocketAddr;
use std::time::Instant;

use axum::extract::Request;
use axum::middleware::Next;
use axum::response::Response;

/// Listens on `addr` (a std listener, so that this happens before any
/// runtime or store exists); the error is the message for the operator.
pub fn listen(addr: SocketAddr) -> Result<std::net::TcpListener, String> {
    let listener = std::net::TcpListener::bind(addr).map_err(|e| listen_message(addr, &e))?;
    // Tokio takes over the socket, which must then not block.
    listener
        .set_nonblocking(true)
        .map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    Ok(listener)
}

/// Why `addr` cannot be listened on, and what to do about it.
pub fn listen_message(addr: SocketAddr, error: &std::io::Error) -> String {
    use std::io::ErrorKind;
    match error.kind() {
        ErrorKind::AddrInUse => format!(
            "cannot listen on {addr}: address already in use; is another `proficio serve` \
             running? choose another with --addr"
        ),
        ErrorKind::PermissionDenied => format!(
            "cannot listen on {addr}: permission denied (ports below 1024 need privileges); \
             choose another with --addr"
        ),
        ErrorKind::AddrNotAvailable => format!(
            "cannot listen on {addr}: the address is not one of this machine's; choose another \
             with --addr"
        ),
        _ => format!("cannot listen on {addr}: {error}"),
    }
}

/// Resolves at the first SIGTERM or Ctrl-C (SIGINT). The server then stops
/// accepting connections and finishes the requests it has.
pub async fn shutdown_signal() {
    let interrupt = async {
        // Without a handler Ctrl-C would end the process at once; if none
        // can be installed, SIGTERM still stops the server gracefully.
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        use tokio::signal::unix::{SignalKind, signal};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                term.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    let which = tokio::select! {
        () = interrupt => "Ctrl-C",
        () = terminate => "SIGTERM",
    };
    let _ = writeln!(
        std::io::stderr().lock(),
        "proficio: {which}: finishing the requests in flight, then stopping"
    );
}

/// Logs one line per request on stderr once it is answered: method, path,
/// status and milliseconds. The query string is left out (it may carry
/// something secret), and so is every header, the `Authorization` one above
/// all. A hand-written layer rather than tower-http's tracing: one line of
/// text is all an operator's journal needs, without a tracing subscriber.
pub async fn log_request(request: Request, next: Next) -> Response {
    let method = request.method().clone();
    let path = request.uri().path().to_owned();
    let started = Instant::now();
    let response = next.run(request).await;
    let elapsed = started.elapsed().as_secs_f64() * 1000.0;
    // A closed stderr must not fail the request, so no `eprintln!` (it panics).
    let _ = writeln!(
        std::io::stderr().lock(),
        "proficio: {method} {path} {} {elapsed:.1} ms",
        response.status().as_u16()
    );
    response
}
