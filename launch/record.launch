<!-- Record a tracking run: every full-rate sample block, the decimated state, tf and the trajectory action. -->
<launch>
  <arg name="ns" default="xystage" doc="namespace of the stage to record" />
  <arg name="bag" default="$(env HOME)/xystage.bag" doc="bag file to write (absolute path; replaced if it exists)" />
  <arg name="buffer_mb" default="1024" doc="rosbag's in-memory buffer, MB (lockstep runs produce samples fast)" />
  <group ns="$(arg ns)">
    <!-- the experiment suite reads the bag's name here, and stops this node to close the bag -->
    <node name="recorder" pkg="rosbag" type="record" required="false" output="log"
          args="--output-name=$(arg bag) --buffsize=$(arg buffer_mb) --tcpnodelay
                /$(arg ns)/samples /$(arg ns)/state /$(arg ns)/joint_states /tf /tf_static /diagnostics
                /$(arg ns)/trajectory/goal /$(arg ns)/trajectory/feedback /$(arg ns)/trajectory/result
                /$(arg ns)/trajectory/status /$(arg ns)/trajectory/cancel">
      <param name="bag" value="$(arg bag)" />
    </node>
  </group>
</launch>
