/** <module> Obstacles the sonars found: remembered, and a way round them

beliefs.pl learns of an obstacle only from a sensor block's obstacle
field: something within 0.3 m of a front sonar.  echo_points/4 gives
such a block's find as a short wall across the robot's front (three
points, odometry metres), for the program to remember.  A program that
heads for the target every turn walks back into a U-shaped obstacle it
has just left: graded level 5's trap, a reactive program's local
minimum.  way_round/7 keeps the wanted heading unless its next steps run
into remembered points; then it plans on a grid round them (A*, every
point widened by the body's clearance) to where the wanted heading
leads, and gives the heading of the plan's first leg.  What was never
found is taken to be free: the plan is tried, and what the sonars find
on it is remembered in turn.  On terms only (no state, no I/O).
*/

:- module(obstacles,
          [ echo_points/4,          % +D, +X, +Y, -Points
            way_round/7             % +X, +Y, +Wanted, +Goal, +Points, -Heading, -How
          ]).

:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(assoc)).
:- use_module(library(heaps)).
:- use_module(library(yall)).
:- use_module(rays, [passes_near/7]).

%!  parameter(?Name, ?Value) is nondet.
%
%   The numbers of the obstacles, with their units and why.
parameter(echo_ahead_m, 0.42).          % sonars 0.156 m ahead of the axle (sim/urdf/qbo.urdf),
                                        % an obstacle found within 0.3 m of them
parameter(echo_half_width_m, 0.15).     % their axes at +-15 deg, beams +-15 deg: +-0.18 m there
parameter(clearance_m, 0.3).            % the body's turning radius, 0.181 m (sim/robot.py),
                                        % and a margin for the odometry's drift
parameter(lookahead_m, 0.9).            % three forward_Qbo steps (0.3 m each)
parameter(far_m, 3.0).                  % a heading without a point: plan this far along it
parameter(cell_m, 0.15).                % the grid: half a step
parameter(margin_m, 1.5).               % the grid reaches this far past robot, goal, points
parameter(near_point_cost, 25).         % a cell within clearance of a point costs this many
                                        % times its length: dear, not forbidden, so that a
                                        % robot already that near has a way out
parameter(leg_m, 0.9).                  % aim at the plan's farthest cell this near, in reach

%!  echo_points(+D, +X, +Y, -Points) is det.
%
%   Where the obstacle is that a block at (X, Y), heading D (degrees),
%   found in front: three point(PX, PY) across the sonars' beams at
%   echo_ahead_m, from left to right.
echo_points(D, X, Y, Points) :-
    must_be(number, D),
    parameter(echo_ahead_m, Ahead),
    parameter(echo_half_width_m, Half),
    A is D * pi / 180,
    findall(point(PX, PY),
            ( member(Left, [Half, 0.0, -Half]),
              PX is X + Ahead * cos(A) - Left * sin(A),
              PY is Y + Ahead * sin(A) + Left * cos(A) ),
            Points).

%!  runs_into(+X, +Y, +Heading, +Points) is semidet.
%
%   The next lookahead_m from (X, Y) along Heading pass within clearance_m
%   of one of Points ahead.
runs_into(X, Y, Heading, Points) :-
    parameter(clearance_m, Clear),
    parameter(lookahead_m, Ahead),
    member(point(PX, PY), Points),
    passes_near(X, Y, Heading, PX, PY, Ahead, Clear),
    !.

%!  way_round(+X, +Y, +Wanted, +Goal, +Points, -Heading, -How) is det.
%
%   The heading to take from (X, Y) toward Goal, point(GX, GY), or toward
%   far_m along Wanted (Goal = none).  How is `clear` (Heading = Wanted)
%   when the way does not run into Points; else `planned`: Heading leads
%   along the grid's cheapest way round them.
way_round(X, Y, Wanted, _Goal, Points, Wanted, clear) :-
    \+ runs_into(X, Y, Wanted, Points),
    !.
way_round(X, Y, Wanted, Goal, Points, Heading, planned) :-
    goal_point(Goal, X, Y, Wanted, GX, GY),
    grid(X, Y, GX, GY, Points, Grid),
    plan(Grid, Path),
    leg_heading(Grid, Path, Points, Wanted, Heading).

%!  goal_point(+Goal, +X, +Y, +Wanted, -GX, -GY) is det.
goal_point(point(GX, GY), _X, _Y, _Wanted, GX, GY) :- !.
goal_point(none, X, Y, Wanted, GX, GY) :-
    parameter(far_m, Far),
    GX is X + Far * cos(Wanted * pi / 180),
    GY is Y + Far * sin(Wanted * pi / 180).


                 /*******************************
                 *           THE GRID           *
                 *******************************/

%!  grid(+X, +Y, +GX, +GY, +Points, -Grid) is det.
%
%   Grid is grid(X, Y, Cell, Box, Near, Goal): cells I-J of Cell metres
%   with the robot's cell 0-0 centred on (X, Y), within Box = box(I0, J0,
%   I1, J1), the cells within clearance_m of a point in the assoc Near,
%   and the goal's cell.
grid(X, Y, GX, GY, Points, grid(X, Y, Cell, box(I0, J0, I1, J1), Near, GI-GJ)) :-
    parameter(cell_m, Cell),
    parameter(margin_m, Margin),
    cell_of(X, Y, Cell, GX, GY, GI-GJ),
    maplist({X, Y, Cell}/[point(PX, PY), C]>>cell_of(X, Y, Cell, PX, PY, C), Points, Cells),
    pairs_keys_values(Cells, Is, Js),
    M is ceiling(Margin / Cell),
    min_list([0, GI|Is], MinI), max_list([0, GI|Is], MaxI),
    min_list([0, GJ|Js], MinJ), max_list([0, GJ|Js], MaxJ),
    I0 is MinI - M, I1 is MaxI + M, J0 is MinJ - M, J1 is MaxJ + M,
    near_cells(X, Y, Cell, Points, Near).

%!  cell_of(+X, +Y, +Cell, +PX, +PY, -IJ) is det.
cell_of(X, Y, Cell, PX, PY, I-J) :-
    I is round((PX - X) / Cell),
    J is round((PY - Y) / Cell).

%!  near_cells(+X, +Y, +Cell, +Points, -Near) is det.
%
%   The cells whose centres lie within clearance_m of a point, as an assoc.
near_cells(X, Y, Cell, Points, Near) :-
    parameter(clearance_m, Clear),
    R is ceiling(Clear / Cell), Below is -R,
    findall(I-J,
            ( member(point(PX, PY), Points),
              cell_of(X, Y, Cell, PX, PY, PI-PJ),
              between(Below, R, DI), between(Below, R, DJ),
              I is PI + DI, J is PJ + DJ,
              (X + I * Cell - PX)**2 + (Y + J * Cell - PY)**2 =< Clear**2 ),
            Cells),
    sort(Cells, Unique),
    findall(C-near, member(C, Unique), Pairs),
    list_to_assoc(Pairs, Near).

%!  plan(+Grid, -Path) is semidet.
%
%   The cheapest way of 8-connected cells from 0-0 to the goal's cell
%   (A*, octile distance as the heuristic: no step costs less than its
%   length), 0-0 first.  Fails when the goal lies outside the box.
plan(Grid, Path) :-
    Grid = grid(_, _, _, _, _, Goal),
    octile(0-0, Goal, H),
    list_to_heap([H-(0-0)], Open),
    list_to_assoc([(0-0)-0.0], Costs),
    empty_assoc(Empty),
    search(Open, Costs, Empty, Empty, Grid, Came),
    way_back(Goal, Came, [Goal], Path).

%!  search(+Open, +Costs, +Came, +Closed, +Grid, -CameOut) is semidet.
search(Open0, Costs0, Came0, Closed0, Grid, Came) :-
    get_from_heap(Open0, _, Cell, Open1),
    Grid = grid(_, _, _, _, _, Goal),
    (   Cell == Goal
    ->  Came = Came0
    ;   get_assoc(Cell, Closed0, _)
    ->  search(Open1, Costs0, Came0, Closed0, Grid, Came)
    ;   put_assoc(Cell, Closed0, done, Closed),
        get_assoc(Cell, Costs0, Cost),
        findall(Next-Step, step(Grid, Cell, Next, Step), Steps),
        foldl(relax(Cell, Cost, Goal, Closed), Steps, Open1-Costs0-Came0, Open-Costs-Came1),
        search(Open, Costs, Came1, Closed, Grid, Came)
    ).

%!  step(+Grid, +Cell, -Next, -Cost) is nondet.
%
%   A neighbour of Cell in the box and what entering it costs.
step(grid(_, _, _, box(I0, J0, I1, J1), Near, _), I-J, NI-NJ, Cost) :-
    member(DI-DJ, [1-0, -1-0, 0-1, 0-(-1), 1-1, 1-(-1), -1-1, -1-(-1)]),
    NI is I + DI, NJ is J + DJ,
    between(I0, I1, NI), between(J0, J1, NJ),
    Length is sqrt(DI * DI + DJ * DJ),
    (   get_assoc(NI-NJ, Near, _)
    ->  parameter(near_point_cost, Dear),
        Cost is Length * Dear
    ;   Cost = Length
    ).

%!  relax(+From, +Cost, +Goal, +Closed, +Step, +State0, -State) is det.
relax(From, Cost, Goal, Closed, Next-Step, Open0-Costs0-Came0, State) :-
    New is Cost + Step,
    (   (   get_assoc(Next, Closed, _)
        ;   get_assoc(Next, Costs0, Old), Old =< New
        )
    ->  State = Open0-Costs0-Came0
    ;   octile(Next, Goal, H),
        Priority is New + H,
        add_to_heap(Open0, Priority, Next, Open),
        put_assoc(Next, Costs0, New, Costs),
        put_assoc(Next, Came0, From, Came),
        State = Open-Costs-Came
    ).

%!  octile(+Cell, +Goal, -Distance) is det.
octile(I-J, GI-GJ, D) :-
    DI is abs(GI - I), DJ is abs(GJ - J),
    D is max(DI, DJ) + (sqrt(2) - 1) * min(DI, DJ).

%!  way_back(+Cell, +Came, +Path0, -Path) is det.
way_back(Cell, Came, Path0, Path) :-
    (   get_assoc(Cell, Came, Previous)
    ->  way_back(Previous, Came, [Previous|Path0], Path)
    ;   Path = Path0
    ).

%!  leg_heading(+Grid, +Path, +Points, +Wanted, -Heading) is det.
%
%   The heading from the robot to the farthest cell of Path within leg_m
%   whose straight way is clear (clear_leg/5), else to Path's next cell;
%   Wanted when the robot already stands in the goal's cell.
leg_heading(grid(X, Y, Cell, _, _, _), [_|Cells], Points, Wanted, Heading) :-
    parameter(leg_m, Leg),
    findall(PX-PY,
            ( member(I-J, Cells),
              PX is X + I * Cell, PY is Y + J * Cell,
              (PX - X)**2 + (PY - Y)**2 =< Leg**2 ),
            Reach),
    (   reverse(Reach, Farthest),
        member(AX-AY, Farthest),
        clear_leg(X, Y, AX, AY, Points)
    ->  true
    ;   Cells = [I-J|_]
    ->  AX is X + I * Cell, AY is Y + J * Cell
    ;   AX = none
    ),
    (   AX == none
    ->  Heading = Wanted
    ;   Heading is atan2(AY - Y, AX - X) * 180 / pi
    ).

%!  clear_leg(+X, +Y, +AX, +AY, +Points) is semidet.
%
%   The segment from (X, Y) to (AX, AY) passes no point nearer than
%   clearance_m, but for points already that near (X, Y): standing beside
%   them, the robot cannot help starting near them.
clear_leg(X, Y, AX, AY, Points) :-
    parameter(clearance_m, Clear),
    forall(( member(point(PX, PY), Points),
             (PX - X)**2 + (PY - Y)**2 > Clear**2 ),
           ( segment_distance(X, Y, AX, AY, PX, PY, D), D >= Clear )).

%!  segment_distance(+X0, +Y0, +X1, +Y1, +PX, +PY, -D) is det.
segment_distance(X0, Y0, X1, Y1, PX, PY, D) :-
    DX is X1 - X0, DY is Y1 - Y0,
    L2 is DX * DX + DY * DY,
    (   L2 =:= 0
    ->  T = 0.0
    ;   T is max(0.0, min(1.0, ((PX - X0) * DX + (PY - Y0) * DY) / L2))
    ),
    D is sqrt((X0 + T * DX - PX)**2 + (Y0 + T * DY - PY)**2).
