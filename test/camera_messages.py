"""A mono8 image and its camera_info with the same header, as the rostests send them."""
import rospy
from sensor_msgs.msg import CameraInfo, Image


def camera_messages(stamp_sec, data, width, height, fx=100.0):
    """Image (`data`: width x height bytes) and CameraInfo stamped `stamp_sec`, in
    camera_optical_frame, with focal length `fx` (both axes) and the principal point at the
    image centre."""
    img = Image()
    img.header.stamp = rospy.Time.from_sec(stamp_sec)
    img.header.frame_id = "camera_optical_frame"
    img.width, img.height, img.encoding, img.step = width, height, "mono8", width
    img.data = data
    info = CameraInfo()
    info.header = img.header
    info.width, info.height = width, height
    info.K = [fx, 0, (width - 1) / 2.0, 0, fx, (height - 1) / 2.0, 0, 0, 1]
    return img, info
