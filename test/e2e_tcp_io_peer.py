#!/usr/bin/env python3
"""rostest peer of test/e2e_tcp_io.test: motoman_driver's select_tool and I/O relay services of the
native motoros_driver, called through rospy with the genpy classes of the vendored motoman_msgs
(a connection at all proves the md5sums), against the emulated YRC1000micro (motoros_sim;
control port 127.0.0.1:50243). What MotoROS answers (/work/shared/motoros-simple-message.md
sections 2.8 and 2.10):

select_tool
  group 0, tool 3: success, the emulator's `status` shows tool=3; group 1 (the YRC1000micro has
  one group): INVALID 3004 GROUPNO; tool 64: INVALID 3017 DATA_TOOLNO; each refusal's message
  names group and tool, and the tool stays 3.
group I/O
  write_group_io 1001 = 165 sets the bits 10010-10017 (read back one by one with
  read_single_io, and as 165 with read_group_io); group 1112 reads OT#891/892 (init done,
  server running) as bits 2 and 3; group 0 and 858993461 (858993461 * 10 wraps to bit 18,
  which ends in 8) cannot be read (1001), group 2001 (external inputs) cannot be written (1002).
M registers
  write_mregister 5 = 65535, read back as register 5 and as 1000005 (MotoROS adds 1000000);
  register 1000 cannot be read (1001), 560 cannot be written (1002); write_single_io 10010 = 2 is
  an invalid value (1003).
controller call failures
  `io-api-error on`: an accepted read answers 1004, a write 1005; off again, the values are back.
Every refusal is success false with a message naming the service, the address (and value) and
the result code; success true has an empty message.
"""
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from e2e_tcp_peer import ctl, emulator_state  # noqa: E402  (imports motoros_msgs first)

import rospy  # noqa: E402
import rostest  # noqa: E402
from motoman_msgs.srv import (ReadGroupIO, ReadMRegister, ReadSingleIO, SelectTool,  # noqa: E402
                              WriteGroupIO, WriteMRegister, WriteSingleIO)

PKG = "motomini_dik"
SERVICES = {
    "select_tool": SelectTool,
    "read_single_io": ReadSingleIO,
    "write_single_io": WriteSingleIO,
    "read_group_io": ReadGroupIO,
    "write_group_io": WriteGroupIO,
    "read_mregister": ReadMRegister,
    "write_mregister": WriteMRegister,
}
MD5 = {  # computed by genmsg from the definitions (tests/md5.rs holds the same)
    "motoman_msgs/SelectTool": "afb2fb884fcd9c28c81c82056d543156",
    "motoman_msgs/ReadGroupIO": "03d3163d23ccb5ce5e6b4c3d424efed3",
    "motoman_msgs/WriteGroupIO": "442d77ce292ab13600e884d7860398a9",
    "motoman_msgs/ReadMRegister": "a3d35ac86126c0934861b8c43f69c8b8",
    "motoman_msgs/WriteMRegister": "6b8bb3bb740ab645ad65c2abec91e614",
}


class Calls(object):
    def __init__(self):
        for name, cls in SERVICES.items():
            rospy.wait_for_service(name, timeout=300)  # the wrapper may be rebuilding the node
            setattr(self, name, rospy.ServiceProxy(name, cls))

    def wait_for_links(self, timeout_s=20.0):
        """Until the driver's motion and I/O links are up: roslaunch starts the driver and the
        emulator together, and a driver that found no emulator retries with back-off (at most
        every 4 s). Tool 0 (the controller's default) and input 10010 are harmless to ask for."""
        end = time.time() + timeout_s
        while True:
            tool, bit = self.select_tool(0, 0), self.read_single_io(10010)
            if tool.success and bit.success:
                return
            if time.time() > end:
                raise AssertionError("driver links not up within %.0f s: %s / %s" % (timeout_s, tool.message, bit.message))
            time.sleep(0.25)


class TcpIo(unittest.TestCase):
    calls = None

    @classmethod
    def setUpClass(cls):
        cls.calls = Calls()
        cls.calls.wait_for_links()

    def refused(self, r, *words):
        """A refusal: success false, the message naming each of `words`."""
        self.assertFalse(r.success, r)
        for w in words:
            self.assertIn(w, r.message)
        print("refused: %s" % r.message)

    def ok(self, r):
        self.assertTrue(r.success, r.message)
        self.assertEqual(r.message, "")
        return r

    def test_0_md5sums(self):
        for cls in SERVICES.values():
            if cls._type in MD5:
                self.assertEqual(cls._md5sum, MD5[cls._type], cls._type)

    def test_1_select_tool(self):
        c = self.calls
        self.ok(c.select_tool(0, 3))
        self.assertEqual(emulator_state()["tool"], "3")
        self.refused(c.select_tool(1, 3), "select_tool", "group 1", "tool 3", "INVALID (3)", "3004 GROUPNO")
        self.refused(c.select_tool(0, 64), "select_tool", "group 0", "tool 64", "3017 DATA_TOOLNO")
        self.refused(c.select_tool(4294967295, 0), "group 4294967295", "3004")
        self.assertEqual(emulator_state()["tool"], "3", "refused selections change nothing")
        self.ok(c.select_tool(0, 0))
        self.assertEqual(emulator_state()["tool"], "0")

    def test_2_group_io(self):
        c = self.calls
        self.ok(c.write_group_io(1001, 0xA5))
        bits = [self.ok(c.read_single_io(10010 + i)).value for i in range(8)]
        self.assertEqual(bits, [1, 0, 1, 0, 0, 1, 0, 1])
        self.assertEqual(self.ok(c.read_group_io(1001)).value, 0xA5)
        self.ok(c.write_single_io(10011, 1))
        self.assertEqual(self.ok(c.read_group_io(1001)).value, 0xA7)
        self.assertEqual(self.ok(c.read_group_io(1112)).value & 0b1100, 0b1100, "OT#891, OT#892")
        self.refused(c.read_group_io(0), "read_group_io 0:", "address cannot be read (1001)")
        self.refused(c.read_group_io(858993461), "read_group_io 858993461:", "(1001)")
        self.refused(c.write_group_io(2001, 1), "write_group_io 2001 = 1:", "address cannot be written (1002)")
        self.refused(c.read_single_io(10018), "read_single_io 10018:", "(1001)")

    def test_3_m_registers(self):
        c = self.calls
        self.ok(c.write_mregister(5, 65535))
        self.assertEqual(self.ok(c.read_mregister(5)).value, 65535)
        self.assertEqual(self.ok(c.read_mregister(1000005)).value, 65535, "MotoROS adds 1000000")
        self.ok(c.write_mregister(559, 7))
        self.assertEqual(self.ok(c.read_mregister(559)).value, 7)
        self.refused(c.read_mregister(1000), "read_mregister 1000:", "address cannot be read (1001)")
        self.refused(c.write_mregister(560, 1), "write_mregister 560 = 1:", "address cannot be written (1002)")
        self.refused(c.write_single_io(10010, 2), "write_single_io 10010 = 2:", "value invalid (1003)")

    def test_4_controller_call_failures(self):
        c = self.calls
        self.ok(c.write_group_io(1002, 9))
        self.assertTrue(ctl("io-api-error on").startswith("ok"))
        try:
            self.refused(c.read_group_io(1002), "read_group_io 1002:", "read API error (1004)")
            self.refused(c.read_mregister(5), "read_mregister 5:", "(1004)")
            self.refused(c.write_mregister(5, 1), "write_mregister 5 = 1:", "write API error (1005)")
            self.refused(c.write_group_io(1002, 0), "write_group_io 1002 = 0:", "(1005)")
            self.refused(c.read_group_io(0), "(1001)")
        finally:
            self.assertTrue(ctl("io-api-error off").startswith("ok"))
        self.assertEqual(self.ok(c.read_group_io(1002)).value, 9)
        self.assertEqual(self.ok(c.read_mregister(5)).value, 65535)


if __name__ == "__main__":
    rospy.init_node("e2e_tcp_io_peer", anonymous=True)
    rostest.rosrun(PKG, "e2e_tcp_io", TcpIo, sys.argv)
