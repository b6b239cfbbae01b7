"""Bags: recording, reading, recovering, replaying and picturing what the graph did.

Pure (no rclpy): the recorder and player nodes in ``stretch_pref.nodes`` and the
``stretch-pref bag`` / ``plot`` / ``render`` commands are thin over this.

Public API::

    BagWriter(path, flush_interval_s=1.0, compression="none")  # rosbag2 v9 MCAP writer
    open_bag(path) -> Bag          # topics, counts, QoS, messages(), json_messages()
    recover(bag, out=None) -> Recovery   # a SIGKILLed bag made complete again
    summarize(bag) -> dict; format_info(dict) -> str   # `bag info`
    redact_json(text) -> str       # clinical text replaced, JSON kept valid
    playback.plan(bag, ...) -> PlayPlan  # what `bag play` offers, from when
    replay_policy.compare(bag, CompiledPolicy) -> dict   # the counterfactual
    plot_bag(bag) -> Canvas; render_policy(draft, levels) -> Canvas; Canvas.save(.svg|.png)
    rerun.recorded_run(bag) / rerun.rerun(run, model=None)   # not re-exported here: it
                                   # imports the pipeline (and litellm) when it runs
"""

from stretch_pref.bags.draw import Canvas
from stretch_pref.bags.info import format_info, summarize
from stretch_pref.bags.plot import plot_bag
from stretch_pref.bags.reader import Bag, JsonMessage, Message, TopicInfo, open_bag
from stretch_pref.bags.recover import Recovery, needs_recovery, recover
from stretch_pref.bags.redact import REDACTED, redact_json
from stretch_pref.bags.render import render_policy
from stretch_pref.bags.replay_policy import compare, format_comparison
from stretch_pref.bags.writer import BagWriter

__all__ = [
    "REDACTED",
    "Bag",
    "BagWriter",
    "Canvas",
    "JsonMessage",
    "Message",
    "Recovery",
    "TopicInfo",
    "compare",
    "format_comparison",
    "format_info",
    "needs_recovery",
    "open_bag",
    "plot_bag",
    "recover",
    "redact_json",
    "render_policy",
    "summarize",
]
