// Reads zero_copy/report from pointer_sink and checks it against ~expect_shared: inside one nodelet
// manager every message must be the publisher's own object; across processes none may be.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_msgs/Int32MultiArray.h>

namespace {

TEST(ZeroCopy, MessagesAreSharedExactlyWhenInOneManager) {
  ros::NodeHandle nh, pnh("~");
  bool expect_shared = true;
  int min_messages = 20;
  pnh.param("expect_shared", expect_shared, true);
  pnh.param("min_messages", min_messages, 20);
  int received = 0, shared = 0;
  ros::Subscriber sub = nh.subscribe<std_msgs::Int32MultiArray>("zero_copy/report", 10,
                                                                [&](const std_msgs::Int32MultiArrayConstPtr& m) {
                                                                  if (m->data.size() >= 2) {  // a third number: pixels in driver memory (capture only)
                                                                    received = m->data[0];
                                                                    shared = m->data[1];
                                                                  }
                                                                });
  // Wait for the condition, bounded by the rostest time-limit; no fixed sleep stands in for sync.
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60.0);
  while (ros::ok() && received < min_messages && ros::WallTime::now() < deadline) ros::spinOnce(), ros::WallDuration(0.01).sleep();
  ASSERT_GE(received, min_messages) << "the sink received too few messages to judge";
  if (expect_shared) EXPECT_EQ(shared, received) << "a message was copied between nodelets of one manager";
  else EXPECT_EQ(shared, 0) << "standalone processes cannot share pointers: the audit is wrong";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "zero_copy_checker");
  return RUN_ALL_TESTS();
}
