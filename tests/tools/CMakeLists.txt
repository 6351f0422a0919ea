# Command-line behaviour of cocarry-model: JSON out, clear errors, non-zero exit on bad input.
set(q0 "0,0,0,0,0,44,0,101,0,-55,0")
add_test(NAME model_cli.fk_at_q0 COMMAND $<TARGET_FILE:cocarry-model> fk --q ${q0} --deg)
set_tests_properties(model_cli.fk_at_q0 PROPERTIES PASS_REGULAR_EXPRESSION "0\\.6400[0-9]*,[^]]*-0\\.0248[0-9]*,[^]]*0\\.3299")
add_test(NAME model_cli.capability_at_q0 COMMAND $<TARGET_FILE:cocarry-model> capability --q ${q0} --deg --payload 1)
set_tests_properties(model_cli.capability_at_q0 PROPERTIES PASS_REGULAR_EXPRESSION "\"sigma1\": 1\\.416")
# The numbers, against values known independently (experiment and platform notes) and finite differences of fk
# (check_model_cli.py says how); the exit status decides.
add_test(NAME model_cli.gravity_payload
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_model_cli.py $<TARGET_FILE:cocarry-model> gravity)
add_test(NAME model_cli.jacobian
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_model_cli.py $<TARGET_FILE:cocarry-model> jacobian)
foreach(case "wrong_count;1,2,3;expected 11 values, got 3"
              "not_a_number;0,0,0,0,0,a,0,0,0,0,0;'a' is not a number"
              "nan;0,0,0,0,0,nan,0,0,0,0,0;not a finite number")
  list(GET case 0 name)
  list(GET case 1 q)
  list(GET case 2 msg)
  add_test(NAME model_cli.rejects_${name}
           COMMAND sh -c "out=$($<TARGET_FILE:cocarry-model> fk --q '${q}' 2>&1); rc=$?; echo \"$out\"; test $rc -eq 2 && echo \"$out\" | grep -q \"${msg}\"")
endforeach()
# Exit status 2 (bad input, as the cases above) and the message.
add_test(NAME model_cli.rejects_missing_urdf
         COMMAND sh -c "out=$($<TARGET_FILE:cocarry-model> fk --q ${q0} --deg --urdf /nonexistent.urdf 2>&1); rc=$?; echo \"$out\"; echo \"exit $rc\"; test $rc -eq 2 && echo \"$out\" | grep -q \"cannot open the file\"")
# cocarry-gmm's TP-GMM fit and regression on CSV (check_tpgmm_cli.py says what is checked).
add_test(NAME gmm_cli.tpgmm_fit_regress
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_tpgmm_cli.py $<TARGET_FILE:cocarry-gmm>)
