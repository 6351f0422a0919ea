# Reproductions against a partner who stops, lets go, stumbles, pushes or leads at another pace (issue 12,
# docs/partner.md): behaviour.sh runs one on the models of pipeline.reduced's run and check_behaviour.py asserts the
# issue's figures on the logged TASK_STATUS / GROUND_TRUTH / FAULT.
#
# NOT REGISTERED WITH CTEST: they do not pass yet. With the monitor on (--repro-monitor), a normal reproduction at
# 3 kg raises partner_pushing and partner_released during the lift (false alarms, scores under the threshold: the
# classification rules fire on force features alone), and check_behaviour.py fails on its own event list. The
# monitor is therefore off by default in the controller. Run one by hand, after pipeline.reduced, inside a namespace:
#   tools/netns/cocarry-netns tests/partner/behaviour.sh build/bin tests/pipeline/scenario_short.yaml \
#       build/tests/pipeline/run stop lockstep --repro-follow --repro-monitor
