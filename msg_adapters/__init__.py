"""
Pure conversions between ``pref_learning_ros`` core objects and ROS 2 messages.

No node logic lives here: every function takes plain values (or messages) and returns messages
(or plain values), so all of it is tested without a running ROS graph. The import graph is
one-way: ``pref_learning_ros.nodes`` -> ``msg_adapters`` -> the ROS-free core.
"""

from .answers import (Answer, ANSWER_GRAMMAR, CHOICE_OF_WORD, HistoryError, parse_answer,
                      parse_history)
from .arrays import matrix_to_msg, msg_to_matrix
from .grid import (get_index, grid_info, grid_to_msg, GridInfo, map_to_world, msg_to_grid,
                   world_to_map)
from .limits import check_text
from .paths import (empty_path, msg_to_path, msg_to_poses, path_to_msg, quaternion_from_yaw,
                    sec_to_stamp, stamp_to_sec, yaw_from_quaternion)
from .planning import (decode_reply, decode_request, encode_error, encode_reply, encode_request,
                       PlanReply, PlanRequest, request_label_id)
from .query import (answer_command, parse_status, parse_summary, query_id_of, query_summary,
                    rejection_hint, status_line, summary_agrees)

__all__ = [
    'ANSWER_GRAMMAR', 'Answer', 'CHOICE_OF_WORD', 'GridInfo', 'PlanReply', 'PlanRequest',
    'HistoryError', 'answer_command', 'check_text', 'decode_reply', 'empty_path', 'decode_request',
    'encode_error', 'encode_reply', 'encode_request', 'get_index', 'grid_info', 'grid_to_msg',
    'map_to_world', 'matrix_to_msg', 'msg_to_grid', 'msg_to_matrix', 'msg_to_path', 'msg_to_poses',
    'parse_answer', 'parse_history', 'parse_status', 'parse_summary', 'path_to_msg',
    'quaternion_from_yaw',
    'query_id_of', 'query_summary', 'summary_agrees', 'rejection_hint', 'request_label_id',
    'sec_to_stamp', 'stamp_to_sec', 'status_line', 'world_to_map', 'yaw_from_quaternion',
]
