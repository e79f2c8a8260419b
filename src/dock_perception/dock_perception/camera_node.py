"""camera_node: frames from a V4L2 device, a video file or a network stream, published.

Publishes `camera/image_raw` (bgr8) and `camera/camera_info` with the same stamp, with
sensor-data QoS. The camera model comes from `camera_info_url` (a camera_info YAML file); without
one the CameraInfo is the uncalibrated all-zero one, as ROS camera drivers publish. When the
source cannot be opened or stops delivering (a device unplugged) the node says so, retries every
`reconnect_period_s` and resumes publishing when the source is back.
"""

from __future__ import annotations

import dataclasses
import sys

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image

from dock_perception.camera_info_yaml import path_of_url, read_camera_info_yaml
from dock_perception.errors import DockPerceptionError, SourceError
from dock_perception.ros_conversions import bgr_to_image, model_to_camera_info
from dock_perception.video_source import VideoSource


@dataclasses.dataclass(frozen=True)
class CameraParams:
    """The node's parameters, read once at start."""

    source: str = '/dev/video0'
    """A V4L2 device (/dev/video0 or an index), a video file, or a stream URL (rtsp://...)."""
    width: int = 640
    """Published width in pixels (frames are resized to it); 0 keeps the source's."""
    height: int = 480
    """Published height in pixels; 0 keeps the source's."""
    rate_hz: float = 30.0
    """Frames published per second."""
    frame_id: str = 'camera_optical_frame'
    """frame_id of both messages."""
    camera_info_url: str = ''
    """camera_info YAML file (file:///path or a path); empty: uncalibrated CameraInfo."""
    loop: bool = True
    """Start a video file again at its end."""
    reconnect_period_s: float = 2.0
    """Seconds between attempts to open a source that failed."""


_DESCRIPTIONS = {
    'source': 'V4L2 device (/dev/video0 or an index), video file path, or stream URL',
    'width': 'published width in pixels; 0 keeps the source width',
    'height': 'published height in pixels; 0 keeps the source height',
    'rate_hz': 'frames published per second',
    'frame_id': 'frame_id of camera/image_raw and camera/camera_info',
    'camera_info_url': 'camera_info YAML (file:///path/camera.yaml); empty: uncalibrated',
    'loop': 'start a video file again when it ends',
    'reconnect_period_s': 'seconds between attempts to reopen a failed source',
}


class CameraNode(Node):
    """Publish frames of one video source at a fixed rate."""

    def __init__(self, **kwargs) -> None:
        super().__init__('camera', **kwargs)
        defaults = CameraParams()
        for field in dataclasses.fields(CameraParams):
            self.declare_parameter(field.name, getattr(defaults, field.name),
                                   ParameterDescriptor(description=_DESCRIPTIONS[field.name]))
        self.params = CameraParams(**{
            f.name: self.get_parameter(f.name).value for f in dataclasses.fields(CameraParams)})
        p = self.params
        if not p.rate_hz > 0:
            raise ValueError(f'rate_hz must be positive, got {p.rate_hz}')
        self._model = None
        if p.camera_info_url:
            _, self._model = read_camera_info_yaml(path_of_url(p.camera_info_url))
        self._source = VideoSource(p.source, p.width, p.height, p.loop)
        self._image_pub = self.create_publisher(Image, 'camera/image_raw',
                                                qos_profile_sensor_data)
        self._info_pub = self.create_publisher(CameraInfo, 'camera/camera_info',
                                               qos_profile_sensor_data)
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
    rclpy.init(args=args)
    try:
        node = CameraNode()
    except (ValueError, DockPerceptionError) as exc:
        rclpy.logging.get_logger('camera').fatal(f'cannot start: {exc}')
        rclpy.try_shutdown()
        sys.exit(2)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
