"""camera_node: frames from a V4L2 device, a video file or a network stream, published.

Publishes `camera/image_raw` (bgr8) and `camera/camera_info` with the same stamp, reliable as
REP-2003 asks of a sensor driver (so RViz's defaults see them; best-effort subscribers match
too). The camera model comes from `camera_info_url` (a camera_info YAML file, as `file://`,
a path or `package://`); without one the CameraInfo is the uncalibrated all-zero one, as ROS
camera drivers publish. When the source cannot be opened or stops delivering (a device
unplugged) the node says so, retries every `reconnect_period_s` and resumes publishing when the
source is back.
"""

from __future__ import annotations

import dataclasses

from dock_ros.params import declare_params, Param
from dock_ros.qos import SENSOR_PUB_QOS
from dock_ros.run import run_node
from rclpy.duration import Duration
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image

from dock_perception.camera_info_yaml import path_of_url, read_camera_info_yaml
from dock_perception.errors import DockPerceptionError, SourceError
from dock_perception.ros_conversions import bgr_to_image, model_to_camera_info
from dock_perception.video_source import VideoSource

PARAMS = {
    'source': Param('/dev/video0', 'V4L2 device (/dev/video0 or an index), video file path, '
                    'or stream URL (rtsp://...)'),
    'width': Param(640, 'published width in pixels (frames are resized to it); 0 keeps the '
                   "source's", low=0, high=16384),
    'height': Param(480, "published height in pixels; 0 keeps the source's", low=0,
                    high=16384),
    'rate_hz': Param(30.0, 'frames published per second', low=0.0, low_open=True, high=1000.0),
    'frame_id': Param('camera_optical_frame', 'frame_id of camera/image_raw and '
                      'camera/camera_info'),
    'camera_info_url': Param('', 'camera_info YAML: file:///path/camera.yaml, a path, or '
                             'package://pkg/path/camera.yaml; empty: uncalibrated'),
    'loop': Param(True, 'start a video file again when it ends'),
    'reconnect_period_s': Param(2.0, 'seconds between attempts to reopen a failed source',
                                low=0.0, low_open=True),
}
"""The node's parameters: default, description and what is allowed (read once at start)."""


@dataclasses.dataclass(frozen=True)
class CameraParams:
    """The node's parameters, read once at start; PARAMS says what each means."""

    source: str
    width: int
    height: int
    rate_hz: float
    frame_id: str
    camera_info_url: str
    loop: bool
    reconnect_period_s: float


class CameraNode(Node):
    """Publish frames of one video source at a fixed rate."""

    def __init__(self, **kwargs) -> None:
        super().__init__('camera', **kwargs)
        self.params = p = CameraParams(**declare_params(self, PARAMS))
        self._model = None
        if p.camera_info_url:
            _, self._model = read_camera_info_yaml(path_of_url(p.camera_info_url))
        self._source = VideoSource(p.source, p.width, p.height, p.loop)
        self._image_pub = self.create_publisher(Image, 'camera/image_raw', SENSOR_PUB_QOS)
        self._info_pub = self.create_publisher(CameraInfo, 'camera/camera_info', SENSOR_PUB_QOS)
        self._retry_at = None
        self._ended = False
        self._frames = 0
        self.create_timer(1.0 / p.rate_hz, self._on_timer)

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        if self._ended or (self._retry_at is not None and now < self._retry_at):
            return
        was_open = self._source.is_open
        try:
            frame = self._source.read()
        except SourceError as exc:
            period = self.params.reconnect_period_s
            self._retry_at = now + Duration(seconds=period)
            self.get_logger().error(f'{exc}; retrying every {period} s',
                                    throttle_duration_sec=max(period, 10.0))
            return
        if not was_open:
            self.get_logger().info(f'opened {self._source.kind} {self._source.source!r}')
        self._retry_at = None
        if frame is None:
            self.get_logger().info(f'end of video file {self._source.source} after '
                                   f'{self._frames} frames (loop:=true repeats it)')
            self._ended = True
            self._source.close()
            return
        stamp = now.to_msg()
        self._image_pub.publish(bgr_to_image(frame, stamp, self.params.frame_id))
        self._info_pub.publish(self._camera_info(frame.shape[1], frame.shape[0], stamp))
        self._frames += 1

    def _camera_info(self, width: int, height: int, stamp) -> CameraInfo:
        if self._model is None:
            msg = CameraInfo()
            msg.header.stamp, msg.header.frame_id = stamp, self.params.frame_id
            msg.width, msg.height = width, height
            return msg
        if (self._model.width, self._model.height) != (width, height):
            self.get_logger().warning(
                f'frames are {width}x{height} but {self.params.camera_info_url} describes '
                f'{self._model.width}x{self._model.height}', throttle_duration_sec=10.0)
        return model_to_camera_info(self._model, stamp, self.params.frame_id)

    def destroy_node(self) -> None:
        """Release the video source, then the node."""
        self._source.close()
        super().destroy_node()


def main(args=None):
    run_node(CameraNode, args, name='camera', refusals=(DockPerceptionError,))


if __name__ == '__main__':
    main()
