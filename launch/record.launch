<!-- Record a tracking run losslessly: every full-rate sample block, the decimated state, tf and the trajectory action. -->
<launch>
  <arg name="ns" default="xystage" doc="namespace of the stage to record" />
  <arg name="bag" default="$(env HOME)/xystage.bag" doc="bag file to write (absolute path; replaced if it exists)" />
  <group ns="$(arg ns)">
    <!-- lossless_recorder, not rosbag record: rosbag's 100-message queues drop sample blocks under lockstep.
         The experiment suite reads ~bag and waits on ~written_end before it stops this node. -->
    <node name="recorder" pkg="xystage_bringup" type="lossless_recorder" required="false" output="screen">
      <param name="bag" value="$(arg bag)" />
      <rosparam param="topics" subst_value="true">
        [samples, state, joint_states, /tf, /tf_static, /diagnostics, trajectory/goal, trajectory/feedback,
         trajectory/result, trajectory/status, trajectory/cancel]
      </rosparam>
    </node>
  </group>
</launch>
