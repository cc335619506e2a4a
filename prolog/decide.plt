/*  decide.plt -- plunit tests for decide.pl, one group per rule.

    $ swipl -g 'load_test_files([]), run_tests' -t halt prolog/decide.pl

    Each test states its expectation as test(Name, Actual == Expected), so
    that a failure prints both.
*/

:- use_module(library(plunit)).
:- use_module(library(memfile)).

%   decide_with(+Answer, +Obj, -Op, -Sent, -Printed): run the main rule of
%   search_target/7 against a server whose looking_Qbo answer is Answer,
%   after a first block that recorded the initial direction 10.0.
decide_with(Answer, Obj, Op, Sent, Printed) :-
    decide:initialize,
    decide:search_target(10.0, 0.5, 0.25, none, 0, user_input, user_output),
    open_string(Answer, In),
    new_memory_file(Mem),
    open_memory_file(Mem, write, Out),
    with_output_to(string(Printed),
                   decide:search_target(-3.0, 1.0, 0.0, Op, Obj, In, Out)),
    close(Out),
    memory_file_to_string(Mem, Sent),
    close(In).

:- begin_tests(search_target_first_time).

test(first_call_is_none, Op == none) :-
    decide:initialize,
    decide:search_target(12.5, 0.2, 0.6, Op, 0, user_input, user_output).

test(first_call_records_the_initial_state, State == initial_state(12.5, 0.2, 0.6)) :-
    decide:initialize,
    decide:search_target(12.5, 0.2, 0.6, _, 0, user_input, user_output),
    State = initial_state(_, _, _),
    decide:State.

test(first_call_retracts_first, fail) :-
    decide:initialize,
    decide:search_target(12.5, 0.2, 0.6, _, 0, user_input, user_output),
    decide:first.

test(initialize_resets_state, States-First == []-true) :-
    decide:initialize,
    decide:search_target(1.0, 2.0, 3.0, _, 0, user_input, user_output),
    decide:initialize,
    findall(D, decide:initial_state(D, _, _), States),
    ( decide:first -> First = true ; First = false ).

:- end_tests(search_target_first_time).

:- begin_tests(search_target_main_rule).

test(found_and_obstacle_searches_toward_target,
     Op-Sent-Printed == search_Qbo(-18.9268259345)-"looking_Qbo\n"-"target found\n") :-
    decide_with("true\n-18.9268259345\n", 1, Op, Sent, Printed).

test(found_and_free_goes_forward_to_target,
     Op-Printed == forward_Qbo(77.109001284)-"target found\n") :-
    decide_with("true\n77.109001284\n", 0, Op, _, Printed).

test(not_found_goes_in_initial_direction,
     Op-Printed == forward_Qbo(10.0)-"target not found\n") :-
    decide_with("false\n0.0\n", 0, Op, _, Printed).

test(not_found_and_obstacle_searches_initial_direction, Op == search_Qbo(10.0)) :-
    decide_with("false\n0.0\n", 1, Op, _, _).

test(crlf_answer_is_accepted, Op == forward_Qbo(5)) :-
    decide_with("true\r\n5\r\n", 0, Op, _, _).

:- end_tests(search_target_main_rule).

:- begin_tests(go_forward).

test(obstacle_gives_search, Op == search_Qbo(30.0)) :-
    decide:go_forward(0.0, 30.0, Op, 1).

test(free_gives_forward, Op == forward_Qbo(30.0)) :-
    decide:go_forward(0.0, 30.0, Op, 0).

test(deterministic, Op == forward_Qbo(1)) :-  % plunit warns on a choicepoint left
    decide:go_forward(0.0, 1, Op, 0).

:- end_tests(go_forward).

:- begin_tests(get_directions).

test(initial_direction, I == -42.0) :-
    decide:initialize,
    decide:search_target(-42.0, 0.0, 0.0, _, 0, user_input, user_output),
    decide:get_directions(17.0, I).

:- end_tests(get_directions).
