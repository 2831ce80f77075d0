"""A mono8 image and its camera_info with the same header, as the rostests send them, and the
publishers and subscribers of a rostest that feeds the chain its camera."""
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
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


class CameraFeed:
    """Publishers of /camera/image_raw and /camera/camera_info, the chain's /egomotion/odom
    (`odom`, in arrival order) and the latest status of each name on /diagnostics (`diag`: name
    -> {key: value}); `connected()` waits up to 30 s for the chain to subscribe to the camera,
    then a second for the rest of its connections."""

    def __init__(self):
        self.img_pub = rospy.Publisher("/camera/image_raw", Image, queue_size=50)
        self.info_pub = rospy.Publisher("/camera/camera_info", CameraInfo, queue_size=50)
        self.odom, self.diag = [], {}
        rospy.Subscriber("/egomotion/odom", Odometry, self.odom.append, queue_size=200)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag, queue_size=50)

    def _on_diag(self, msg):
        for s in msg.status:
            self.diag[s.name] = {kv.key: kv.value for kv in s.values}

    def connected(self):
        deadline = time.time() + 30
        while time.time() < deadline and (self.img_pub.get_num_connections() == 0 or
                                          self.info_pub.get_num_connections() == 0):
            time.sleep(0.1)
        ok = self.img_pub.get_num_connections() > 0
        time.sleep(1.0)
        return ok

    def send(self, img, info):
        self.info_pub.publish(info)
        self.img_pub.publish(img)

    def status(self, suffix):
        """The statuses whose name ends with `suffix` (e.g. "egomotion: estimator")."""
        return [v for k, v in self.diag.items() if k.endswith(suffix)]
