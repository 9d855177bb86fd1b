//! A node's service servers: the library's own type over the middleware's
//! (ros2-client's DDS server today), as [`crate::pubsub`] is for topics, so
//! that the nodes name no middleware type. A server knows its service's
//! name; it hands out the waiting requests ([`Server::take_requests`]) and
//! answers one by its [`RequestId`] ([`Server::respond`]). It is a mio
//! source: the executor wakes on a request.

use crate::RosError;
use ros2_client::service::RmwRequestId;
use ros2_client::Message;

/// Which request a response answers: the client's identity and its sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RequestId(RmwRequestId);

/// The most requests one [`Server::take_requests`] hands out, so that a
/// flood cannot hold the node's loop.
pub const MAX_REQUESTS_PER_TAKE: usize = 1000;

/// Serves `Req` -> `Resp` on one service.
pub struct Server<Req: Message, Resp: Message> {
    service: String,
    dds: ros2_client::Server<Req, Resp>,
}

impl<Req: Message + Clone + 'static, Resp: Message + 'static> Server<Req, Resp> {
    /// Wraps ros2-client's server of `service`.
    pub(crate) fn dds(service: String, dds: ros2_client::Server<Req, Resp>) -> Server<Req, Resp> {
        Server { service, dds }
    }

    /// The requests waiting, in arrival order (at most
    /// [`MAX_REQUESTS_PER_TAKE`]); one that cannot be read is logged, with
    /// the service's name, and skipped.
    pub fn take_requests(&self) -> Vec<(RequestId, Req)> {
        let mut out = Vec::new();
        for _ in 0..MAX_REQUESTS_PER_TAKE {
            match self.dds.receive_request() {
                Ok(Some((id, request))) => out.push((RequestId(id), request)),
                Ok(None) => break,
                Err(e) => tracing::warn!(service = %self.service, error = %e, "request unreadable"),
            }
        }
        out
    }

    /// Sends `response` to the client of request `id`; the error names the service.
    pub fn respond(&self, id: RequestId, response: Resp) -> Result<(), RosError> {
        self.dds.send_response(id.0, response).map_err(|e| RosError::Respond { service: self.service.clone(), reason: e.to_string() })
    }
}

source_through!(Server<Req, Resp>, dds, Req: Message + 'static, Resp: Message + 'static);
