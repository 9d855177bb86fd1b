//! `/rosout` for our `tracing` logs: ROS 2 tools (`ros2 topic echo
//! /rosout`, rqt_console, Foxglove's log panel) see what our nodes say.
//! [`RosoutLayer`] is a `tracing` layer; a node joins it with [`attach`],
//! after which every event at INFO or above from our own crates on that
//! thread is published as rcl_interfaces/msg/Log with the node's name (one
//! node per thread, which is how `oil node` and `oil launch --in-process`
//! run them).

use ros2_client::builtin_interfaces::Time;
use ros2_client::log::LogLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};
use std::cell::{Cell, RefCell};
use std::fmt::Write;
use tracing::field::{Field, Visit};
use tracing::{Event, Level, Metadata, Subscriber};
use tracing_subscriber::filter::{filter_fn, FilterFn, Filtered};
use tracing_subscriber::layer::{Context, Layer};
use tracing_subscriber::registry::LookupSpan;

thread_local! {
    static NODE: RefCell<Option<(NodeLoggingHandle, String)>> = const { RefCell::new(None) };
    /// Set while publishing: ros2-client logs what it publishes, which must not loop back.
    static PUBLISHING: Cell<bool> = const { Cell::new(false) };
}

/// Sends this thread's logs to `/rosout` as node `name`.
pub fn attach(handle: NodeLoggingHandle, name: &str) {
    NODE.with(|n| *n.borrow_mut() = Some((handle, name.to_string())));
}

/// Targets whose events go to `/rosout`: our crates.
fn ours(target: &str) -> bool {
    target.starts_with("oil")
}

/// The ROS 2 severity of a `tracing` level.
pub fn ros_level(level: &Level) -> LogLevel {
    match *level {
        Level::ERROR => LogLevel::Error,
        Level::WARN => LogLevel::Warn,
        Level::INFO => LogLevel::Info,
        _ => LogLevel::Debug,
    }
}

/// The event's message followed by its other fields as `name=value`.
#[derive(Default)]
struct Text(String);

impl Visit for Text {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            let rest = std::mem::take(&mut self.0);
            let _ = write!(self.0, "{value:?}{}{rest}", if rest.is_empty() { "" } else { " " });
        } else {
            let sep = if self.0.is_empty() { "" } else { " " };
            let _ = write!(self.0, "{sep}{}={value:?}", field.name());
        }
    }

    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.record_debug(field, &format_args!("{value}"));
        } else {
            let sep = if self.0.is_empty() { "" } else { " " };
            let _ = write!(self.0, "{sep}{}={value}", field.name());
        }
    }
}

/// The `tracing` layer that publishes to `/rosout`; use it through [`layer`].
pub struct RosoutLayer;

/// [`RosoutLayer`] with its own filter (INFO and above from our crates), so
/// that it changes nothing for the other layers and keeps DDS's own debug
/// events as cheap as without it.
pub fn layer<S>() -> Filtered<RosoutLayer, FilterFn, S>
where
    S: Subscriber + for<'a> LookupSpan<'a>,
{
    RosoutLayer.with_filter(filter_fn(wanted as fn(&Metadata<'_>) -> bool))
}

/// The log filter of our binaries when neither `RUST_LOG` nor `--log` says otherwise.
pub const DEFAULT_LOG: &str = "warn,rustdds=off,ros2_client::distributions=error";

/// Installs the process's logging: stderr as `RUST_LOG` (or else `filter`)
/// says, and our nodes' INFO and above on `/rosout` ([`layer`]).
pub fn init_logging(filter: &str) -> Result<(), crate::RosError> {
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    let bad = |e: &dyn std::fmt::Display| crate::RosError::Args(format!("log filter `{filter}`: {e}"));
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .or_else(|_| tracing_subscriber::EnvFilter::try_new(filter))
        .map_err(|e| bad(&e))?;
    let filter = filter.add_directive("ros2_client::rosout=off".parse().map_err(|e| bad(&e))?);
    tracing_subscriber::registry()
        .with(tracing_subscriber::fmt::layer().with_writer(std::io::stderr).with_filter(filter))
        .with(layer())
        .try_init()
        .map_err(|e| bad(&e))
}

/// The events the layer publishes: INFO and above from our crates.
fn wanted(meta: &Metadata<'_>) -> bool {
    ours(meta.target()) && *meta.level() <= Level::INFO
}

impl<S: Subscriber> Layer<S> for RosoutLayer {
    fn on_event(&self, event: &Event<'_>, _ctx: Context<'_, S>) {
        let meta = event.metadata();
        if !wanted(meta) || PUBLISHING.get() {
            return;
        }
        NODE.with(|n| {
            let node = n.borrow();
            let Some((handle, name)) = node.as_ref() else { return };
            let mut text = Text::default();
            event.record(&mut text);
            PUBLISHING.set(true);
            handle.rosout_raw(
                Time::now(),
                ros_level(meta.level()),
                name,
                &text.0,
                meta.file().unwrap_or(""),
                meta.module_path().unwrap_or(""),
                meta.line().unwrap_or(0),
            );
            PUBLISHING.set(false);
        });
    }
}
