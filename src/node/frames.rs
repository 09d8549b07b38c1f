//! tf for the nodes: `/tf` and `/tf_static` (`tf2_msgs/TFMessage`) kept in the core's
//! [`FrameTree`], so that the `obstacles` topic's markers may come in any frame with a
//! transform to the planning frame (a camera's `camera_link`). A transform that cannot be rigid
//! is logged, naming the message's index and frames, and skipped.

use std::sync::{Arc, Mutex};

use motomini_dik::frames::FrameTree;
use rosrust_msg::tf2_msgs::TFMessage;

/// The transforms of `/tf` and `/tf_static`, kept in `tree` as they come (two subscribers:
/// keep them alive).
pub fn subscribe(tree: &Arc<Mutex<FrameTree>>) -> Result<Vec<rosrust::Subscriber>, String> {
    [("/tf", false), ("/tf_static", true)]
        .into_iter()
        .map(|(topic, is_static)| {
            let tree = tree.clone();
            rosrust::subscribe(topic, 100, move |msg: TFMessage| {
                let mut tree = tree.lock().unwrap();
                for (k, t) in msg.transforms.iter().enumerate() {
                    let (v, r) = (&t.transform.translation, &t.transform.rotation);
                    let set = tree.set(
                        &t.header.frame_id,
                        &t.child_frame_id,
                        [v.x, v.y, v.z],
                        [r.x, r.y, r.z, r.w],
                        t.header.stamp.seconds(),
                        is_static,
                    );
                    if let Err(e) = set {
                        rosrust::ros_err!("{topic}: transforms[{k}] skipped: {e}");
                    }
                }
            })
            .map_err(|e| format!("subscribe {topic}: {e}"))
        })
        .collect()
}
