"""The arm tab: MERA in a scene (side view in the arm plane), a target, the ranked IK
solutions, and a planned motion played back in the view.

Every number comes from :mod:`mera.arm` (:func:`~mera.arm.scene.load_scene`,
:func:`~mera.arm.kinematics.arm_fk`, :func:`~mera.arm.ik.solve_arm_ik`,
:func:`~mera.arm.planning.plan_motion`, :func:`~mera.arm.trajectory.time_parametrize`); this
package draws them. Bounded work per request: the IK uses mera's default sampling (200 lengths,
48 approach angles for ``any``); one motion is planned at a time, with at most
:data:`PLAN_TIME` s per attempt and :data:`PLAN_ATTEMPTS` attempts; the playback is at most
:data:`MAX_FRAMES` frames, each one forward-kinematics call.

* :mod:`~mera.app.arm.context`: the scene, the arm, the bounds of a request;
* :mod:`~mera.app.arm.figures`: the side view;
* :mod:`~mera.app.arm.layout`: the controls and views;
* :mod:`~mera.app.arm.callbacks`: IK, planning and playback.
"""
